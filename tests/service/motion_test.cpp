// Arrest is judged on |V|: a top wall ringing backwards after sliding is
// still moving, for the Run condition and for the arrest event alike.
#include <gtest/gtest.h>

#include "service/conditions.h"

namespace gouge::service {
namespace {

constexpr double kDt = 0.1;  // [t0]

MotionSample at(long step, double velocity) { return {step, step * kDt, velocity, 0.0, 0.0}; }

TEST(Arrest, ConditionNeedsSmallSpeedNotSmallSignedVelocity) {
    v1::Condition c;
    c.set_kind(v1::Condition::ARREST);
    StopCondition arrest(c, kDt, MotionThresholds{});
    bool held = false;
    for (long k = 0; k < 2000; ++k) held = held || arrest.update(at(k, -7e-5));  // 200 t0 backwards
    EXPECT_FALSE(held);
    for (long k = 2000; k < 3000 && !held; ++k) held = arrest.update(at(k, 5e-6));
    EXPECT_TRUE(held);
}

TEST(Arrest, EventWaitsForTheRingingToDecay) {
    MotionWatch watch(kDt, MotionThresholds{});
    std::vector<MotionEvent> events;
    long k = 0;
    for (; k < 1000; ++k) watch.update(at(k, 2e-3), events);  // sliding: failure
    ASSERT_EQ(events.back().kind, "failure");
    events.clear();
    for (; k < 3000; ++k) watch.update(at(k, -7e-5), events);  // ringing backwards
    for (const auto& e : events) EXPECT_NE(e.kind, "arrest");
    for (; k < 4000; ++k) watch.update(at(k, 1e-6), events);
    ASSERT_FALSE(events.empty());
    EXPECT_EQ(events.back().kind, "arrest");
}

}  // namespace
}  // namespace gouge::service
