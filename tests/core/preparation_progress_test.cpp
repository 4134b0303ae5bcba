// The preparation tells its caller where it is after every step, so a large
// layer is heard from and can be abandoned within a step (a signal); telling
// changes nothing in the packing. Its cost is estimated before it starts.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/preparation/packing.h"
#include "core/preparation/preparation_estimate.h"
#include "test_support.h"

namespace gouge {
namespace {

TEST(PreparationProgress, EveryStepInStageOrderAndTheSamePacking) {
    const Scene scene = test::small_scene("{}", 200, 3);
    std::vector<std::string> stages;
    long last = 0, calls = 0;
    bool increasing = true;
    PreparationReport report;
    const WorldState watched = prepare_layer(scene, &report, [&](const PreparationProgress& p) {
        ++calls;
        increasing &= p.steps >= last;
        last = p.steps;
        if (stages.empty() || stages.back() != p.stage) stages.push_back(p.stage);
    }).export_state();
    EXPECT_TRUE(increasing);
    EXPECT_EQ(last, report.steps);
    EXPECT_GE(calls, report.steps);  // after every step, and once at the end
    EXPECT_EQ(stages, (std::vector<std::string>{"growing", "compacting", "relaxing"}));
    const WorldState plain = prepare_layer(scene).export_state();
    EXPECT_EQ(watched.grains.x, plain.grains.x);
    EXPECT_EQ(watched.grains.z, plain.grains.z);
}

TEST(PreparationProgress, ACallbackThatThrowsAbandonsIt) {
    const Scene scene = test::small_scene("{}", 200, 3);
    long seen = 0;
    try {
        prepare_layer(scene, nullptr, [&](const PreparationProgress& p) {
            seen = p.steps;
            if (p.steps == 100) throw PreparationCancelled("stop at 100");
        });
        ADD_FAILURE() << "the preparation ran on";
    } catch (const PreparationCancelled& e) {
        EXPECT_EQ(std::string(e.what()), "stop at 100");
    }
    EXPECT_EQ(seen, 100);
}

TEST(PreparationEstimate, GrowsWithTheLayerAndReadsAsText) {
    const PreparationEstimate small = estimate_preparation(parse_scene(R"({"grains": {"interior": 1000}})"));
    const PreparationEstimate huge = estimate_preparation(parse_scene(R"({"grains": {"interior": 20000000}})"));
    // 20 million grains: the figure the issue saw grow past 6.9 GB.
    EXPECT_GT(huge.peak_bytes, 1.4e10);
    EXPECT_LT(huge.peak_bytes, 1.7e10);
    EXPECT_LT(small.peak_bytes, 1e7);
    EXPECT_GT(huge.seconds(1), 3600.0);
    EXPECT_LT(huge.seconds(2), huge.seconds(1));
    EXPECT_EQ(bytes_text(1.51e10), "15.1 GB");
    EXPECT_EQ(bytes_text(6e6), "6 MB");
    EXPECT_EQ(duration_text(30), "30 s");
    EXPECT_EQ(duration_text(600), "10 min");
    EXPECT_EQ(duration_text(3 * 3600 + 20 * 60), "3 h 20 min");
}

}  // namespace
}  // namespace gouge
