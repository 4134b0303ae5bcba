// Load control: in a static prepared packing under sigma_n and tau = 0.2
// sigma_n, the grain contacts must carry the applied loads, on the top wall
// and, through the layer, on the bottom wall.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/preparation/packing.h"
#include "test_support.h"

namespace gouge {
namespace {

TEST(LoadBalance, ContactForcesCarryTheAppliedStresses) {
    const Scene scene = test::small_scene();
    World world = prepare_layer(scene);
    ASSERT_NEAR(world.loads().tau, 0.2 * world.loads().sigma_n, 1e-18);
    const double l = world.box_length();
    const double normal_load = world.loads().sigma_n * l;  // stress × l × d̄
    const double shear_load = world.loads().tau * l;

    // The step from tau = 0 to 0.2 sigma_n starts a small slip event (about
    // 0.6 d̄ for this packing, over ~1e4 steps); wait until the top wall has
    // been at rest for three chunks of 1000 steps, then average.
    int quiet = 0;
    long settle = 0;
    for (; settle < 60000 && quiet < 3; settle += 1000) {
        world.run(1000);
        quiet = std::abs(world.top_wall().vx) < 2e-5 ? quiet + 1 : 0;
    }
    ASSERT_EQ(quiet, 3) << "the layer did not come to rest under tau = 0.2 sigma_n";
    const long steps = test::sanitizer_build() ? 4000 : 10000;
    const Grains& g = world.grains();
    double top_x = 0, top_z = 0, bottom_x = 0, bottom_z = 0;
    const double vx_start = world.top_wall().vx, vz_start = world.top_wall().vz;
    for (long k = 0; k < steps; ++k) {
        world.step();
        top_x += world.top_wall().contact_fx / steps;
        top_z += world.top_wall().contact_fz / steps;
        for (int b = g.bottom_begin(); b < g.bottom_begin() + g.n_bottom; ++b) {
            bottom_x += g.fx[b] / steps;
            bottom_z += g.fz[b] / steps;
        }
    }
    // The time-averaged force on a body is its momentum change over the
    // window divided by the window: at rest that is small, so the contacts
    // must balance the loads. 1% allows the weakly damped vibration left in
    // a 300-grain layer (interior momentum swings of ~4e-3 against a load
    // impulse of 2.4 over 700 t0: ~0.3%); a wrong sign, a missing l or d̄
    // factor, or a lost wall contact would be off by 100% or more.
    std::printf("[ measured ] settled after %ld steps\n", settle);
    const double wall_mass = world.top_wall().mass;
    std::printf("[ measured ] top-wall momentum change / load impulse: x %.2e, z %.2e\n",
                wall_mass * (world.top_wall().vx - vx_start) / (shear_load * steps * world.dt()),
                wall_mass * (world.top_wall().vz - vz_start) / (normal_load * steps * world.dt()));
    // Contacts push the top wall up and back against tau...
    test::report("top wall contact fz vs sigma_n*l, rel. error", std::abs(top_z / normal_load - 1),
                 0.01);
    test::report("top wall contact fx vs -tau*l, rel. error", std::abs(-top_x / shear_load - 1),
                 0.01);
    EXPECT_NEAR(top_z / normal_load, 1.0, 0.01);
    EXPECT_NEAR(-top_x / shear_load, 1.0, 0.01);
    // ...and the layer presses the bottom wall down and drags it along +x.
    test::report("bottom row fz vs -sigma_n*l, rel. error", std::abs(-bottom_z / normal_load - 1),
                 0.01);
    test::report("bottom row fx vs tau*l, rel. error", std::abs(bottom_x / shear_load - 1), 0.01);
    EXPECT_NEAR(-bottom_z / normal_load, 1.0, 0.01);
    EXPECT_NEAR(bottom_x / shear_load, 1.0, 0.01);
}

}  // namespace
}  // namespace gouge
