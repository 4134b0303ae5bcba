// The undrained fluid model (undrained_fluid.h): one pressure for the layer,
// answering its dilation and leaking to the reservoir over the layer's
// diffusion time.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/fluid/model_choice.h"
#include "core/fluid/pore_fluid.h"
#include "core/fluid/undrained_fluid.h"
#include "core/observe.h"
#include "core/preparation/packing.h"
#include "test_support.h"

namespace gouge {
namespace {

constexpr double kSigma = 1e-3;

// fluid: the scene's fluid section ("" for a dry scene).
Scene scene(const std::string& fluid, double tau = 0.0) {
    return parse_scene(R"({"grains": {"interior": 300, "aspect": 2.0, "seed": 5},
        "integration": {"c_dt": 0.2}, "load": {"sigma_n": 1e-3, "tau": )" +
                       std::to_string(tau) + "}" + (fluid.empty() ? "" : R"(, "fluid": )" + fluid) + "}");
}

// The layer every test starts from, prepared dry (as packings are).
const WorldState& prepared() {
    static const WorldState start = prepare_layer(scene("")).export_state();
    return start;
}

const UndrainedFluid& lumped(const World& w) { return dynamic_cast<const UndrainedFluid&>(*w.coupling()); }

// A step of P_inj on a layer whose wall is held (h fixed, so t_diff fixed):
// backward Euler gives P_n = P_inj·(1 − (1 + dt/t_diff)^−n) exactly, which
// must lie between 0 and P_inj at every step (maximum principle) and within
// the scheme's error, (dt/t_diff)/2 of the step at most, of the slowest
// mode's P_inj·(1 − exp(−t/t_diff)).
TEST(FluidUndrainedModel, PressureStepRelaxesOnTheLayersDiffusionTime) {
    const Scene s = scene(R"({"model": "undrained", "k_c": 1e-6, "p_initial": 0})");
    World w(s, prepared());
    w.reset_fluid(0.0);
    w.hold_top_wall(true);
    const double p_inj = 2e-4;
    w.set_loads({kSigma, 0.0, p_inj});
    const double t_diff = lumped(w).layer(w.top_wall()).diffusion_time;
    const double a = w.dt() / t_diff;
    ASSERT_LT(a, 0.05) << "the step must resolve t_diff for the comparison";
    double worst_scheme = 0, worst_mode = 0;
    bool bounded = true;
    const long steps = static_cast<long>(3 * t_diff / w.dt());
    for (long n = 1; n <= steps; ++n) {
        w.step();
        const double p = lumped(w).pressure();
        bounded &= p >= 0.0 && p <= p_inj;
        worst_scheme = std::max(worst_scheme, std::abs(p - p_inj * (1 - std::pow(1 + a, -static_cast<double>(n)))));
        worst_mode = std::max(worst_mode, std::abs(p - p_inj * (1 - std::exp(-n * w.dt() / t_diff))));
    }
    test::report("P against backward Euler's closed form [E]", worst_scheme, 1e-12 * p_inj);
    test::report("P against exp(-t/t_diff) [E]", worst_mode, 0.5 * a * p_inj);
    EXPECT_TRUE(bounded);
    EXPECT_LE(worst_scheme, 1e-12 * p_inj);
    EXPECT_LE(worst_mode, 0.5 * a * p_inj);
    const Observables o = observe(w);
    EXPECT_EQ(o.top_pressure, lumped(w).pressure());
    EXPECT_EQ(o.diffusion_time, t_diff);
    EXPECT_EQ(w.top_wall().fluid_fz, lumped(w).pressure() * w.box_length());
}

// Its t_diff is the coupled model's on the same packing: the same
// 4h²/(π²D), with the layer's mean porosity for the nodes' (the coupled
// model takes the series mean of the rows' k, so a layer denser at its walls
// has a lower k_eff: within 15 %, and what it was is printed).
TEST(FluidUndrainedModel, DiffusionTimeIsTheCoupledModelsOfTheSameLayer) {
    World lumped_world(scene(R"({"model": "undrained"})"), prepared());
    World coupled_world(scene("{}"), prepared());
    lumped_world.reset_fluid(0.0);
    coupled_world.reset_fluid(0.0);
    const double lumped_t = observe(lumped_world).diffusion_time;
    const double coupled_t = observe(coupled_world).diffusion_time;
    test::report("|t_diff undrained / coupled - 1|", std::abs(lumped_t / coupled_t - 1), 0.15);
    EXPECT_NEAR(lumped_t / coupled_t, 1.0, 0.15);
    // On 1 d̄ cells too: their deposit is as wide as the 2 d̄ grid's, so the
    // permeability does not follow the spacing (45 % apart without it).
    World cells_world(scene(R"({"coupling": "compact", "grid": "cells", "spacing": 1})"), prepared());
    cells_world.reset_fluid(0.0);
    const double cells_t = observe(cells_world).diffusion_time;
    test::report("|t_diff undrained / coupled on 1 d̄ cells - 1|", std::abs(lumped_t / cells_t - 1), 0.15);
    EXPECT_NEAR(lumped_t / cells_t, 1.0, 0.15);
}

// The fluid's volume balance on a sheared, dilating layer whose wall moves
// freely: step by step βφh̄·(P' − P) + (h' − h) = inflow·dt, so the sums over
// the run agree to rounding. And the layer's dilation must have lowered P
// below P_inj (dilatancy hardening): a check that the coupling has its sign.
TEST(FluidUndrainedModel, StorageAndDilationBalanceTheInflow) {
    const double p_inj = 3e-4;
    const Scene s = scene(R"({"model": "undrained", "k_c": 1e-7, "p_initial": 3e-4})", 0.5 * (kSigma - p_inj));
    World w(s, prepared());
    w.set_loads({kSigma, 0.5 * (kSigma - p_inj), p_inj});
    w.reset_fluid(p_inj);
    const double beta = s.fluid->beta;
    double stored = 0, inflow = 0, scale = 0;
    const double h0 = w.coupling()->saved_state()->height;
    for (int n = 0; n < 4000; ++n) {
        const double p = lumped(w).pressure(), h = w.coupling()->saved_state()->height;
        w.step();
        const FluidState& f = *w.coupling()->saved_state();
        const double h_mean = 0.5 * (h + f.height);
        stored += beta * f.porosity[0] * h_mean * (f.pressure[0] - p) + (f.height - h);
        inflow += lumped(w).bottom_flux() * w.dt();
        scale += std::abs(f.height - h);
    }
    const double dilation = w.coupling()->saved_state()->height - h0;
    test::report("|storage + dilation - inflow| [d̄]", std::abs(stored - inflow), 1e-12 * scale);
    EXPECT_LE(std::abs(stored - inflow), 1e-12 * scale);
    ASSERT_GT(dilation, 1e-3) << "the sheared layer was meant to dilate";
    EXPECT_LT(lumped(w).pressure(), p_inj);
}

// A checkpoint (export, rebuild, go on) continues bit for bit.
TEST(FluidUndrainedModel, ContinuesExactlyFromItsSavedState) {
    const Scene s = scene(R"({"model": "undrained", "k_c": 1e-6})", 2e-4);
    World a(s, prepared());
    a.set_loads({kSigma, 2e-4, 1e-4});
    a.run(300);
    World b(s, a.export_state());
    a.run(300);
    b.run(300);
    EXPECT_EQ(a.state_hash(), b.state_hash());
    EXPECT_EQ(a.export_state().fluid.pressure, b.export_state().fluid.pressure);
}

TEST(FluidUndrainedModel, RefusesTheStateOfAnotherModel) {
    World coupled(scene("{}"), prepared());
    const WorldState state = coupled.export_state();
    ASSERT_GT(state.fluid.pressure.size(), 1u);
    try {
        World w(scene(R"({"model": "undrained"})"), state);
        FAIL() << "a coupled grid's state was taken";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("undrained model keeps one"), std::string::npos) << e.what();
    }
}

// Info's verdict: at the default permeability the pressure diffuses within
// the grains' motion (ratio well below 100) and undrained is flagged; at a
// permeability 1e6 times lower it is not.
TEST(FluidUndrainedModel, ModelChoiceFlagsItWhereDiffusionIsFast) {
    World at_default(scene(R"({"model": "undrained"})"), prepared());
    const FluidModelChoice fast = assess_fluid_model(at_default);
    EXPECT_LT(fast.ratio, kUndrainedRatioLimit);
    EXPECT_TRUE(fast.poor) << fast.note;
    EXPECT_NE(fast.note.find("undrained model is a poor choice"), std::string::npos) << fast.note;
    World tight(scene(R"({"model": "undrained", "k_c": 3e-12})"), prepared());
    const FluidModelChoice slow = assess_fluid_model(tight);
    EXPECT_GT(slow.ratio, kUndrainedRatioLimit);
    EXPECT_FALSE(slow.poor) << slow.note;
}

}  // namespace
}  // namespace gouge
