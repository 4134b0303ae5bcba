// The coupling between grains and pore fluid exchanges energy without making
// any. With no flow, the fluid stores E_f = Σ_m storage_m P_m²/2 and loses
// Σ_m P_m q_m per unit time (q: the solids' volume flux out of node m); the
// grains and the top wall must gain exactly that, Σ_i F_i·u_i + F_wall·v_top,
// for every velocity field. This holds when the force is the transpose of
// the divergence (PoreFluid::build_cell_table). A force that is not (the
// gradient of P's bilinear interpolant, as before) makes energy out of
// nothing, which only diffusion takes away: at low permeability it kept a
// layer at rest shaking for ever.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <random>

#include "core/fluid/pore_fluid.h"
#include "core/observe.h"
#include "core/preparation/packing.h"
#include "test_support.h"

namespace gouge {
namespace {

nlohmann::json wet_scene(double k_c, const std::string& form = "central") {
    nlohmann::json fluid = test::fluid_form(form);
    fluid["k_c"] = k_c;
    return {{"name", "fluid-energy-test"}, {"grains", {{"interior", 300}, {"seed", 5}}}, {"fluid", fluid}};
}

class FluidEnergyCoupling : public ::testing::TestWithParam<const char*> {};

TEST_P(FluidEnergyCoupling, GrainForcesAreTheTransposeOfTheSolidDivergence) {
    World world = prepare_layer(parse_scene(wet_scene(1e-6, GetParam()).dump()));
    PoreFluid* fluid = world.mutable_pore_fluid();
    ASSERT_NE(fluid, nullptr);
    Grains& g = world.mutable_grains();
    TopWall& wall = world.mutable_top_wall();
    // A pressure field with gradients in both directions: a few fluid steps
    // of a layer shaken by random velocities, then one more random field
    // whose power is compared.
    std::mt19937_64 random(11);
    std::normal_distribution<double> speed(0.0, 1e-3);
    auto shake = [&] {
        for (int i = 0; i < g.n_interior; ++i) {
            g.vx[i] = speed(random);
            g.vz[i] = speed(random);
        }
        wall.vz = speed(random);
    };
    for (int k = 0; k < 5; ++k) {
        shake();
        fluid->advance(g, wall, 0.0, 0.5);
    }
    shake();
    fluid->advance(g, wall, 0.0, 0.5);
    for (int i = 0; i < g.size(); ++i) g.fx[i] = g.fz[i] = 0.0;
    fluid->add_forces(g, wall);

    double grains_gain = wall.fluid_fz * wall.vz, scale = std::fabs(grains_gain);
    for (int i = 0; i < g.n_interior; ++i) {
        grains_gain += g.fx[i] * g.vx[i] + g.fz[i] * g.vz[i];
        scale += std::fabs(g.fx[i] * g.vx[i]) + std::fabs(g.fz[i] * g.vz[i]);
    }
    const auto& p = fluid->state().pressure;
    const auto& q = fluid->deposit().q;
    double fluid_loss = 0;
    for (std::size_t m = 0; m < p.size(); ++m) fluid_loss += p[m] * q[m];
    // The central form divides by the nodes' solid, A(1 − φ), which is the
    // grains' only where φ is not clamped; the compact form by its faces' own.
    if (std::string(GetParam()) == "central") {
        ASSERT_EQ(observe_fluid(*fluid).clamped_porosity_nodes, 0) << "the identity holds where φ is not clamped";
    }
    ASSERT_GT(scale, 0.0);
    // Round-off of sums of ~1000 terms of mixed sign: 1e-12 of their
    // magnitudes. The interpolant force missed by 2.4e-2 of them.
    test::report("|power on solids − power lost by fluid| / scale", std::fabs(grains_gain - fluid_loss) / scale,
                 1e-12);
    EXPECT_NEAR(grains_gain, fluid_loss, 1e-12 * scale);
}

INSTANTIATE_TEST_SUITE_P(BothForms, FluidEnergyCoupling,
                         ::testing::Values("central", "compact_rows", "cells", "validated"));

// The kinetic energy of `scene` sampled every 50 steps over the 2000 t0 that
// follow `watch` t0 of running: its largest and mean values [E·d̄³].
std::pair<double, double> kinetic_energy_after(const nlohmann::json& scene, double watch) {
    World world = prepare_layer(parse_scene(scene.dump()));
    world.run(static_cast<long>(watch / world.dt()));
    double largest = 0, sum = 0;
    int samples = 0;
    const long window = static_cast<long>(2000.0 / world.dt()), every = 50;
    for (long s = 0; s < window; s += every, ++samples) {
        world.run(every);
        const double ke = observe(world, ContactCount::skipped).kinetic_energy;
        largest = std::max(largest, ke);
        sum += ke;
    }
    return {largest, sum / samples};
}

// k_c = 1e-9 d̄²: the diffusion time (1e5 t0) is ten times the momentum
// time, so the fluid barely damps anything. With no shear load nothing
// drives the grains: a layer prepared at rest must stay at rest, whatever
// the pressure does, unless the coupling makes energy (3e-13 E·d̄³ measured
// on 1 d̄ cells), on 1 d̄ cells and on the default form.
TEST(FluidEnergy, ALayerAtRestStaysAtRestAtLowPermeability) {
    for (const char* form : {"cells", "validated"}) {
        nlohmann::json scene = wet_scene(1e-9, form);
        scene["load"] = {{"tau_over_sigma_n", 0.0}};
        const auto [largest, mean] = kinetic_energy_after(scene, test::sanitizer_build() ? 2000.0 : 8000.0);
        std::printf("[ measured ] %s\n", form);
        test::report("at rest: largest kinetic energy in 2000 t0 [E·d̄³]", largest, 1e-9);
        EXPECT_LT(largest, 1e-9) << form;
    }
}

// Under tau = 0.2 sigma_n, before the transpose force, a prepared layer kept
// a kinetic energy of 1e-5 to 1e-3 E·d̄³ (wall velocities of 1e-3 d̄/t0, pore
// pressure swinging by half of sigma_n) for as long as it was watched
// (1.2e-5 in this window). A coupling that makes no energy leaves what the
// load does: on the central form of 2 d̄ wall rows a burst of 0.5 d̄ of slip
// that compacts and pressurises the layer, then rest (3.4e-9 here); on 1 d̄
// cells a slower creep (about 1e-5 d̄/t0, compacting and pressurising, with
// micro-slips up to a few 1e-6 E·d̄³: docs/fluid.md, "Where the reservoir
// meets the layer"; mean 1.6e-7 here); on the default form (2 d̄ cells with
// the grains' drag) as measured below. The mean over the window tells them
// from the energy-making form.
TEST(FluidEnergy, ALoadedLayerCreepsWithoutMakingEnergyAtLowPermeability) {
    for (const char* form : {"central", "cells", "validated"}) {
        const auto [largest, mean] = kinetic_energy_after(wet_scene(1e-9, form), test::sanitizer_build() ? 4000.0 : 8000.0);
        std::printf("[ measured ] %s: largest kinetic energy in 2000 t0 %.2e E·d̄³\n", form, largest);
        // A tenth of the energy-making form's least, a hundred times the central form's.
        test::report("under tau: mean kinetic energy in 2000 t0 [E·d̄³]", mean, 1e-6);
        EXPECT_LT(mean, 1e-6) << form;
    }
}

}  // namespace
}  // namespace gouge
