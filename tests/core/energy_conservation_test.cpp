// Without damping and friction, with both walls fixed, the layer is a
// conservative system: kinetic + elastic energy must stay constant.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/observe.h"
#include "core/preparation/packing.h"
#include "core/rng.h"
#include "test_support.h"

namespace gouge {
namespace {

// Random velocities of order 1e-3 d̄/t0 (and spins, if asked), so that the
// packing has energy to conserve or to lose.
void stir(World& world, bool spin) {
    Rng rng(11);
    Grains& g = world.mutable_grains();
    for (int i = 0; i < g.n_interior; ++i) {
        g.vx[i] = 1e-3 * rng.normal();
        g.vz[i] = 1e-3 * rng.normal();
        if (spin) g.omega[i] = 1e-3 * rng.normal();
    }
}

TEST(EnergyConservation, UndampedFrictionlessPackingWithFixedWalls) {
    const Scene prepared_scene = test::small_scene(R"({"gamma_n": 0, "mu_g": 0})");
    const World prepared = prepare_layer(prepared_scene);

    // Velocity Verlet is symplectic, but each contact that opens or closes
    // passes the kink of the one-sided spring, which leaves an energy error
    // of high order in dt. With velocities ~1e-3 this packing rearranges
    // continually; at the default c_dt = 0.1 those errors add up to ~2e-3
    // over 5e4 steps, at c_dt = 0.0125 to ~2e-5 over 1e5 steps, so the run
    // uses c_dt = 0.0125 and the bound 1e-4 is 5x above the measured drift.
    Scene scene = prepared_scene;
    scene.integration.c_dt = 0.0125;
    WorldState state = prepared.export_state();
    World world(scene, std::move(state.grains), std::move(state.wall));
    world.hold_top_wall(true);
    stir(world, /*spin=*/false);

    auto energy = [&] { return observe(world).kinetic_energy + elastic_energy(world); };
    const double e0 = energy();
    const double ke0 = observe(world).kinetic_energy;
    const long steps = test::sanitizer_build() ? 20000 : 100000;
    double worst = 0.0, ke_min = ke0, ke_max = ke0;
    for (long k = 0; k < steps; k += 100) {
        world.run(100);
        const double ke = observe(world).kinetic_energy;
        ke_min = std::min(ke_min, ke);
        ke_max = std::max(ke_max, ke);
        worst = std::max(worst, std::abs(energy() / e0 - 1.0));
    }
    test::report("max |E(t)/E(0) - 1|", worst, 1e-4);
    EXPECT_LT(worst, 1e-4);
    // The test means something only if energy really moved between kinetic
    // and elastic form and the neighbour list was rebuilt along the way.
    EXPECT_GT(ke_max - ke_min, 0.1 * ke0);
    EXPECT_GT(world.neighbours().builds, 2);
    // With the top wall held it must not have moved at all.
    EXPECT_EQ(world.top_wall().z, prepared.top_wall().z);
}

TEST(EnergyConservation, DampingAndFrictionDissipate) {
    // The same packing with the default contact law must lose energy: a sign
    // error in the dashpot or the friction would inject it instead.
    const Scene scene = test::small_scene();
    World world = prepare_layer(scene);
    world.hold_top_wall(true);
    stir(world, /*spin=*/true);
    auto energy = [&] { return observe(world).kinetic_energy + elastic_energy(world); };
    double previous = energy();
    const double e0 = previous, ke0 = observe(world).kinetic_energy;
    for (int k = 0; k < 20; ++k) {
        world.run(500);
        const double e = energy();
        // Non-increasing up to the integrator's own error (1e-4, as above).
        EXPECT_LT(e, previous * (1 + 1e-4)) << "after " << (k + 1) * 500 << " steps";
        previous = e;
    }
    // 700 t0 is hundreds of contact times: most of the injected kinetic energy is gone.
    std::printf("[ measured ] energy lost / kinetic energy injected = %.3f (must exceed 0.5)\n",
                (e0 - previous) / ke0);
    EXPECT_LT(previous, e0 - 0.5 * ke0);
}

}  // namespace
}  // namespace gouge
