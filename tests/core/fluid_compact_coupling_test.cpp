// The central-difference coupling cannot see a pressure that alternates from
// row to row: the force at a node reads the rows on either side, which
// agree. The compact coupling reads neighbouring rows (compact_coupling.h),
// so the same field pushes every grain. docs/fluid.md, "An odd-even mode of
// the coupling".
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/fluid/model_choice.h"
#include "core/fluid/pore_fluid.h"
#include "core/preparation/packing.h"
#include "test_support.h"

namespace gouge {
namespace {

// The largest |fluid force| on an interior grain [E·d̄²] when the pressure is
// `amplitude` on odd rows and 0 on even ones, uniform along each row.
double largest_force_of_alternating_rows(const char* coupling, double amplitude) {
    const nlohmann::json j = {{"name", "odd-even"},
                              {"grains", {{"interior", 300}, {"seed", 5}}},
                              {"fluid", {{"k_c", 1e-6}, {"coupling", coupling}}}};
    World world = prepare_layer(parse_scene(j.dump()));
    FluidState state = world.pore_fluid()->state();
    for (int row = 0; row < state.nz; ++row)
        for (int i = 0; i < state.nx; ++i) state.pressure[row * state.nx + i] = row % 2 ? amplitude : 0.0;
    state.grain_fx.clear();
    state.grain_fz.clear();
    Grains g = world.grains();
    TopWall wall = world.top_wall();
    PoreFluid fluid(world.scene(), g, wall, world.scene().box_length(), state);
    for (int i = 0; i < g.size(); ++i) g.fx[i] = g.fz[i] = 0.0;
    fluid.add_forces(g, wall);
    double largest = 0.0;
    for (int i = 0; i < g.n_interior; ++i) largest = std::max(largest, std::hypot(g.fx[i], g.fz[i]));
    return largest;
}

TEST(FluidCompactCoupling, SeesThePressureModeTheCentralFormCannot) {
    const double amplitude = 1e-4;  // [E]
    // Central: every node's difference is between two rows of the same
    // parity, so every force is exactly zero (no rounding enters: the two
    // pressures are equal).
    const double central = largest_force_of_alternating_rows("central", amplitude);
    test::report("central form: largest grain force of the alternating mode", central, 0.0);
    EXPECT_EQ(central, 0.0);
    // Compact: a grain of volume ~0.5 d̄³ between two rows feels about
    // V·ΔP/((1 − φ)·dz) ≈ 0.5·1e-4/(0.8·2) ≈ 3e-5; a tenth of that is a
    // conservative floor for the largest of 300.
    const double compact = largest_force_of_alternating_rows("compact", amplitude);
    test::report("compact form: largest grain force of the alternating mode", compact, 3e-6);
    EXPECT_GT(compact, 3e-6);
}

// Info's note warns where the coupled model lets the pressure run ahead of
// flow (t_diff/zeta_v ≥ 0.1), with the measured miss of the form in force
// and the form that missed least; where diffusion is fast it does not.
TEST(FluidCompactCoupling, InfoWarnsWhereTheCouplingCarriesThePressure) {
    auto choice = [](double k_c, nlohmann::json fluid) {
        fluid["k_c"] = k_c;
        const nlohmann::json j = {
            {"name", "coupling-note"}, {"grains", {{"interior", 300}, {"seed", 5}}}, {"fluid", fluid}};
        return assess_fluid_model(prepare_layer(parse_scene(j.dump())));
    };
    const FluidModelChoice central = choice(1e-8, nlohmann::json::object());
    ASSERT_GE(central.ratio, kCouplingRatioLimit) << central.note;
    EXPECT_TRUE(central.coupling_poor);
    EXPECT_NE(central.note.find("fluid.grain_drag true missed it least"), std::string::npos) << central.note;
    const FluidModelChoice best = choice(1e-8, {{"coupling", "compact"}, {"grid", "cells"}, {"spacing", 1.0}});
    EXPECT_TRUE(best.coupling_poor) << best.note;
    EXPECT_NE(best.note.find("0.17–0.33"), std::string::npos) << best.note;
    EXPECT_NE(best.note.find("fluid.grain_drag true missed it by 0.08–0.23"), std::string::npos) << best.note;
    const FluidModelChoice dragged =
        choice(1e-8, {{"coupling", "compact"}, {"grid", "cells"}, {"spacing", 1.0}, {"grain_drag", true}});
    EXPECT_NE(dragged.note.find("the grains' drag) a P_inj step"), std::string::npos) << dragged.note;
    EXPECT_EQ(dragged.note.find("fluid.grain_drag true"), std::string::npos) << dragged.note;
    // A drag of another law or factor is named with its own measured miss, or
    // said not to be measured: never given another form's figure.
    nlohmann::json single = {{"coupling", "compact"}, {"grid", "cells"}, {"spacing", 1.0}, {"grain_drag", true},
                             {"grain_drag_law", "single_grain"}};
    const FluidModelChoice single_grain = choice(1e-8, single);
    EXPECT_NE(single_grain.note.find("drag (single_grain)) a P_inj step"), std::string::npos) << single_grain.note;
    EXPECT_NE(single_grain.note.find("0.04–0.17"), std::string::npos) << single_grain.note;
    single["grain_drag_factor"] = 5.0;
    const FluidModelChoice unmeasured = choice(1e-8, single);
    EXPECT_NE(unmeasured.note.find("times 5) was not measured"), std::string::npos) << unmeasured.note;
    EXPECT_EQ(unmeasured.note.find("0.0"), std::string::npos) << unmeasured.note;
    const FluidModelChoice fast = choice(1e-5, nlohmann::json::object());
    ASSERT_LT(fast.ratio, kCouplingRatioLimit) << fast.note;
    EXPECT_FALSE(fast.coupling_poor) << fast.note;
}

// The central form needs wall rows: asked for on cells, the scene is refused
// naming the key.
TEST(FluidCompactCoupling, CentralCouplingOnCellsIsRefusedByName) {
    const nlohmann::json j = {{"name", "central-cells"},
                              {"grains", {{"interior", 300}}},
                              {"fluid", {{"coupling", "central"}, {"grid", "cells"}}}};
    try {
        parse_scene(j.dump());
        FAIL() << "accepted the central coupling on cells";
    } catch (const SceneError& e) {
        EXPECT_EQ(e.key(), "fluid.grid");
        EXPECT_NE(std::string(e.what()).find("wall_rows"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace gouge
