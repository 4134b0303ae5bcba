// The skin guard: a body that moves more than the neighbour skin in one step
// stops the step before the neighbour list is rebuilt from the blown-up
// positions, with a message naming the body, the distance and the knob.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/preparation/packing.h"
#include "core/world.h"
#include "test_support.h"

namespace gouge {
namespace {

World prepared() { return prepare_layer(test::small_scene()); }

std::string refusal_of_step(World& w) {
    try {
        w.step();
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    return "";
}

// The speed at which one step covers `fraction` of the skin.
double speed_for(const World& w, double fraction) { return fraction * w.scene().integration.skin / w.dt(); }

TEST(SkinGuard, AGrainFasterThanTheSkinPerStepEndsTheStep) {
    World w = prepared();
    const int i = w.grains().n_interior / 2;
    const std::int64_t id = w.grains().id[i];
    w.mutable_grains().vx[i] = speed_for(w, 1.5);
    const long builds = w.neighbours().builds;
    const std::string what = refusal_of_step(w);
    ASSERT_FALSE(what.empty()) << "a grain moving 1.5 skins in a step must be refused";
    EXPECT_NE(what.find("grain " + std::to_string(id)), std::string::npos) << what;
    EXPECT_NE(what.find("integration.skin"), std::string::npos) << what;
    EXPECT_NE(what.find("integration.c_dt"), std::string::npos) << what;
    EXPECT_EQ(w.neighbours().builds, builds) << "no rebuild from the refused positions";
}

TEST(SkinGuard, ANonFiniteVelocityIsNamed) {
    World w = prepared();
    w.mutable_grains().vz[3] = std::numeric_limits<double>::quiet_NaN();
    const std::string what = refusal_of_step(w);
    EXPECT_NE(what.find("non-finite velocity"), std::string::npos) << what;
}

TEST(SkinGuard, TheTopWallIsWatchedToo) {
    World w = prepared();
    w.mutable_top_wall().vz = -speed_for(w, 2.0);
    const std::string what = refusal_of_step(w);
    EXPECT_NE(what.find("the top wall"), std::string::npos) << what;
}

// Just under the skin per step is allowed: the guard is about what the list
// cannot follow, not a speed limit on physics it can (a rebuild follows).
TEST(SkinGuard, MotionUnderTheSkinPerStepIsAllowed) {
    World w = prepared();
    const int i = w.grains().n_interior / 2;
    w.mutable_grains().vx[i] = speed_for(w, 0.9);
    EXPECT_EQ(refusal_of_step(w), "");
    EXPECT_TRUE(std::isfinite(w.grains().x[0]));
}

}  // namespace
}  // namespace gouge
