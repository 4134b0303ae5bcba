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
#include "core/scene/packing.h"
#include "test_support.h"

namespace gouge {
namespace {

nlohmann::json wet_scene(double k_c, const char* coupling = "central") {
    return {{"name", "fluid-energy-test"},
            {"grains", {{"interior", 300}, {"seed", 5}}},
            {"fluid", {{"k_c", k_c}, {"coupling", coupling}}}};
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
    const FluidObservables o = observe_fluid(*fluid);
    ASSERT_EQ(o.clamped_porosity_nodes, 0) << "the identity holds where the porosity is not clamped";
    ASSERT_GT(scale, 0.0);
    // Round-off of sums of ~1000 terms of mixed sign: 1e-12 of their
    // magnitudes. The interpolant force missed by 2.4e-2 of them.
    test::report("|power on solids − power lost by fluid| / scale", std::fabs(grains_gain - fluid_loss) / scale,
                 1e-12);
    EXPECT_NEAR(grains_gain, fluid_loss, 1e-12 * scale);
}

INSTANTIATE_TEST_SUITE_P(BothForms, FluidEnergyCoupling, ::testing::Values("central", "compact"));

TEST(FluidEnergy, ALayerAtRestStaysAtRestAtLowPermeability) {
    // k_c = 1e-9 d̄²: the diffusion time (1e5 t0) is ten times the momentum
    // time, so the fluid barely damps anything. Before the transpose force a
    // prepared layer under tau = 0.2 sigma_n kept a kinetic energy of 1e-5 to
    // 1e-3 E·d̄³ (wall velocities of 1e-3 d̄/t0, pore pressure swinging by
    // half of sigma_n) for as long as it was watched (1.2e-5 in this
    // window); now it decays with the contacts' damping (3.4e-9 here).
    World world = prepare_layer(parse_scene(wet_scene(1e-9).dump()));
    const double watch = test::sanitizer_build() ? 4000.0 : 8000.0;  // [t0]
    world.run(static_cast<long>(watch / world.dt()));
    double largest = 0;
    const long window = static_cast<long>(2000.0 / world.dt()), every = 50;
    for (long s = 0; s < window; s += every) {
        world.run(every);
        largest = std::max(largest, observe(world, ContactCount::skipped).kinetic_energy);
    }
    test::report("largest kinetic energy in the last 2000 t0 [E·d̄³]", largest, 1e-6);
    EXPECT_LT(largest, 1e-6);
}

}  // namespace
}  // namespace gouge
