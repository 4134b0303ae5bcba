// The order of the time-stepping error, measured rather than assumed: the
// same layer (compacting under sigma_n and sheared, so contacts open and
// close and tangential springs load and slip) is run for the same simulated
// time at c_dt = 0.2, 0.1, 0.05, 0.025 and 0.0125 from one state, and the
// positions of successive halvings are compared. Velocity Verlet is second
// order for smooth forces; contacts that start and end between steps, the
// dashpot's velocity at the half step and the tangential spring's update
// from the relative velocity make it first order here, as a single
// collision's restitution (ContactCollision) already shows: the ratio of
// successive differences says which. The window is short (a few binary
// collision times' worth of steps at the largest step), so chaos has not
// yet amplified round-off to the size of the differences.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "core/preparation/packing.h"
#include "test_support.h"

namespace gouge {
namespace {

Scene scene_with(double c_dt) {
    char json[256];
    std::snprintf(json, sizeof json,
                  R"({"grains": {"interior": 300, "seed": 7}, "integration": {"c_dt": %.17g},)"
                  R"( "load": {"tau": 4e-4}})",
                  c_dt);
    return parse_scene(json);
}

// Root mean square distance between the same grains (by permanent id) in
// two worlds [d̄]: the whole layer's error, not that of its one fastest
// grain in its one hardest collision.
double rms_position_gap(const World& a, const World& b) {
    const Grains& ga = a.grains();
    const Grains& gb = b.grains();
    std::vector<int> where(ga.size());
    for (int i = 0; i < gb.size(); ++i) where[gb.id[i]] = i;
    const double l = a.box_length();
    double sum = 0;
    for (int i = 0; i < ga.n_interior; ++i) {
        const int j = where[ga.id[i]];
        const double dx = std::remainder(ga.x[i] - gb.x[j], l), dz = ga.z[i] - gb.z[j];
        sum += dx * dx + dz * dz;
    }
    return std::sqrt(sum / ga.n_interior);
}

TEST(TimeStepOrder, PositionsConvergeAtTheMeasuredOrder) {
    World start = lay_out_layer(scene_with(0.1));
    start.run(8000);
    const WorldState state = start.export_state();
    const double c_dt[] = {0.2, 0.1, 0.05, 0.025, 0.0125};
    const long base_steps = 64;  // at c_dt = 0.2; each halving doubles them, so all end at one time
    std::vector<World> worlds;
    for (int k = 0; k < 5; ++k) {
        worlds.emplace_back(scene_with(c_dt[k]), state);
        worlds.back().rebuild_neighbours();
        worlds.back().run(base_steps << k);
    }
    // The clocks sum their steps, so they agree to rounding only.
    for (int k = 1; k < 5; ++k) ASSERT_NEAR(worlds[k].time(), worlds[0].time(), 1e-12 * worlds[0].time());
    double gap[4];
    for (int k = 0; k < 4; ++k) gap[k] = rms_position_gap(worlds[k], worlds[k + 1]);
    for (int k = 0; k < 3; ++k) {
        const double order = std::log2(gap[k] / gap[k + 1]);
        std::printf("[ measured ] c_dt %.4g -> %.4g: rms gap %.3e d̄; next halving %.3e d̄; order %.2f\n",
                    c_dt[k], c_dt[k + 1], gap[k], gap[k + 1], order);
    }
    std::printf("[ measured ] window %.3g t0 (%ld steps at c_dt 0.2)\n", worlds[0].time() - state.time, base_steps);
    // The order over the three halvings together: one halving's ratio
    // scatters with the trajectory (0.65–1.55 in a build with other
    // floating-point contractions), their product much less (0.93 and 0.98
    // in the two builds). It must be at least 0.7, which a first-order
    // scheme meets with room; and every halving must shrink the difference.
    const double overall = std::log2(gap[0] / gap[3]) / 3.0;
    std::printf("[ measured ] order over the three halvings: %.2f\n", overall);
    EXPECT_GT(overall, 0.7);
    for (int k = 0; k < 3; ++k) EXPECT_LT(gap[k + 1], gap[k]) << "halving " << k;
    // And the differences are far above round-off (a one-ulp change stays
    // below 1e-12 d̄ over such a window: SkinIsSpeedOnly).
    EXPECT_GT(gap[3], 1e-10);
}

}  // namespace
}  // namespace gouge
