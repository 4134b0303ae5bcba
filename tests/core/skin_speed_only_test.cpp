// The neighbour skin is a speed knob only: the list holds every pair within
// d_max + skin and is rebuilt before any grain moves skin/2, so the set of
// touching pairs, and with it the physics, does not depend on the skin. What
// the skin changes is when the list is rebuilt and grains re-sorted, and so
// the order in which per-grain forces are summed: round-off. Granular motion
// is chaotic, so round-off grows; the test therefore measures a skin change
// against a one-ulp perturbation of the same state, the size round-off has.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <string>
#include <vector>

#include "core/preparation/packing.h"
#include "test_support.h"

namespace gouge {
namespace {

Scene scene_with(double skin, double gamma_n = 0.5) {
    char json[256];
    std::snprintf(json, sizeof json,
                  R"({"grains": {"interior": 300, "seed": 7}, "integration": {"skin": %.17g},)"
                  R"( "contact": {"gamma_n": %.17g}})",
                  skin, gamma_n);
    return parse_scene(json);
}

// Largest distance between the same grain (by permanent id) in two worlds.
double largest_position_gap(const World& a, const World& b) {
    const Grains& ga = a.grains();
    const Grains& gb = b.grains();
    std::vector<int> where(ga.size());
    for (int i = 0; i < gb.size(); ++i) where[gb.id[i]] = i;
    double gap = std::fabs(a.top_wall().x - b.top_wall().x);
    for (int i = 0; i < ga.n_interior; ++i) {
        const int j = where[ga.id[i]];
        gap = std::max(gap, std::hypot(ga.x[i] - gb.x[j], ga.z[i] - gb.z[j]));
    }
    return gap;
}

// A world continuing from `state` under `scene`, its list built afresh (as
// at a restore), so every world compared below starts from the same rebuild.
World continue_from(const Scene& scene, const WorldState& state) {
    World w(scene, state);
    w.rebuild_neighbours();
    return w;
}

TEST(SkinIsSpeedOnly, ASkinChangeIsRoundOffWhereAOnePpmPhysicsChangeIsNot) {
    // A layer compacting under sigma_n and sheared: contacts open and close,
    // grains move and the list is rebuilt many times in the window.
    World start = lay_out_layer(scene_with(0.2));
    start.run(3000);
    const WorldState state = start.export_state();

    World reference = continue_from(scene_with(0.2), state);
    World thin = continue_from(scene_with(0.1), state);
    World thick = continue_from(scene_with(0.4), state);
    // The gauge: the smallest physics change worth the name, the normal
    // damping of every contact raised by one part in a million.
    World damped = continue_from(scene_with(0.2, 0.5 * (1 + 1e-6)), state);
    // Round-off itself: one ulp on one position.
    World nudged = continue_from(scene_with(0.2), state);
    double& x = nudged.mutable_grains().x[17];
    x = std::nextafter(x, 1e9);

    const long builds_before[] = {reference.neighbours().builds, thin.neighbours().builds,
                                  thick.neighbours().builds};
    const long early = 250, window = test::sanitizer_build() ? 500 : 2000;
    double thin_early = 0, thick_early = 0, damped_early = 0;
    for (long done = 0; done < window; done += early) {
        for (World* w : {&reference, &thin, &thick, &damped, &nudged}) w->run(early);
        std::printf("[ measured ] after %4ld steps, largest gap [d̄]: skin 0.1 %.1e, skin 0.4 %.1e, "
                    "gamma_n +1e-6 %.1e, one ulp %.1e\n",
                    done + early, largest_position_gap(reference, thin), largest_position_gap(reference, thick),
                    largest_position_gap(reference, damped), largest_position_gap(reference, nudged));
        if (done == 0) {
            thin_early = largest_position_gap(reference, thin);
            thick_early = largest_position_gap(reference, thick);
            damped_early = largest_position_gap(reference, damped);
            // The three lists really differed: each skin rebuilt a different
            // number of times in these steps.
            const long builds[] = {reference.neighbours().builds - builds_before[0],
                                   thin.neighbours().builds - builds_before[1],
                                   thick.neighbours().builds - builds_before[2]};
            std::printf("[ measured ] rebuilds in the first %ld steps: skin 0.2 %ld, 0.1 %ld, 0.4 %ld\n",
                        early, builds[0], builds[1], builds[2]);
            EXPECT_GT(builds[1], builds[0]);
            EXPECT_LT(builds[2], builds[0]);
        }
    }
    // Positions are about 10 d̄, whose ulp is 1.8e-15: 1e-12 allows a few
    // hundred ulps of summation-order round-off (2e-14 measured). A contact
    // missed or added for a single step would move a grain by about
    // overlap·c_dt² ≈ 1e-5 d̄; the gauge shows what a 1e-6 change of the
    // law does in the same steps (2e-8 measured).
    EXPECT_LT(thin_early, 1e-12);
    EXPECT_LT(thick_early, 1e-12);
    EXPECT_GT(damped_early, 1e-10);
    // Over the whole window round-off grows chaotically, and stays many
    // orders below what the one-ppm change has grown to (measured ratio
    // 5e-7 after 2000 steps).
    const double damped_late = largest_position_gap(reference, damped);
    EXPECT_LT(largest_position_gap(reference, thin), 1e-4 * damped_late);
    EXPECT_LT(largest_position_gap(reference, thick), 1e-4 * damped_late);
}

}  // namespace
}  // namespace gouge
