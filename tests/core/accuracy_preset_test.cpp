// The "accuracy" presets: each sets the defaults of the speed knobs it names,
// keys the scene gives win, and a preset a scene cannot use is refused with a
// message naming it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "core/scene/accuracy_preset.h"
#include "core/scene/scene.h"

namespace gouge {
namespace {

using ::testing::HasSubstr;

TEST(AccuracyPreset, SetsTheTimeStepAndTheFluidInterval) {
    for (const AccuracyPreset& p : accuracy_presets()) {
        const Scene dry = parse_scene(R"({"accuracy": ")" + p.name + R"("})");
        EXPECT_EQ(dry.integration.c_dt, p.c_dt) << p.name;
        EXPECT_EQ(dry.accuracy, p.name);
        const Scene wet = parse_scene(R"({"accuracy": ")" + p.name + R"(", "fluid": {"k_c": 1e-6}})");
        ASSERT_TRUE(wet.fluid.has_value());
        EXPECT_EQ(wet.fluid->n_f, p.n_f) << p.name;
        EXPECT_FALSE(p.measured.empty()) << p.name << " must say what was measured for it";
    }
    // Without a preset the scene's own defaults stay.
    const Scene plain = parse_scene(R"({"fluid": {}})");
    EXPECT_EQ(plain.integration.c_dt, IntegrationSpec{}.c_dt);
    EXPECT_EQ(plain.fluid->n_f, FluidSpec{}.n_f);
    EXPECT_EQ(plain.accuracy, "");
}

TEST(AccuracyPreset, ExplicitKeysWin) {
    const Scene s = parse_scene(
        R"({"accuracy": "fast", "integration": {"c_dt": 0.07}, "fluid": {"n_f": 3}})");
    EXPECT_EQ(s.integration.c_dt, 0.07);
    EXPECT_EQ(s.fluid->n_f, 3);
    const Scene by_collision = parse_scene(R"({"accuracy": "fast", "integration": {"steps_per_collision": 50}})");
    EXPECT_LT(by_collision.integration.c_dt, 0.05) << "50 steps per collision is a finer step than fast's";
}

TEST(AccuracyPreset, WrittenSceneReadsBackTheSame) {
    const Scene s = parse_scene(R"({"accuracy": "balanced", "fluid": {}})");
    const Scene again = parse_scene(scene_to_json(s));
    EXPECT_EQ(again.accuracy, "balanced");
    EXPECT_EQ(again.integration.c_dt, s.integration.c_dt);
    EXPECT_EQ(again.fluid->n_f, s.fluid->n_f);
}

TEST(AccuracyPreset, UnknownOrUnusablePresetIsRefused) {
    try {
        parse_scene(R"({"accuracy": "quick"})");
        ADD_FAILURE() << "an unknown preset was accepted";
    } catch (const SceneError& e) {
        EXPECT_EQ(e.key(), "accuracy");
        EXPECT_THAT(e.what(), HasSubstr("\"quick\""));
        EXPECT_THAT(e.what(), HasSubstr("balanced, fast, reference"));
    }
    // A contact law whose stability limit is below fast's c_dt = 0.2: the
    // error names the preset, not a key the scene never wrote.
    const std::string stiff = R"({"contact": {"kt_over_kn": 10, "gamma_n": 1.4}})";
    const double limit = parse_scene(stiff).c_dt_limit();
    ASSERT_LT(limit, 0.2) << "this law must be too stiff for the fast preset";
    try {
        parse_scene(R"({"accuracy": "fast", "contact": {"kt_over_kn": 10, "gamma_n": 1.4}})");
        ADD_FAILURE() << "a preset above the stability limit was accepted";
    } catch (const SceneError& e) {
        EXPECT_EQ(e.key(), "accuracy");
        EXPECT_THAT(e.what(), HasSubstr("give integration.c_dt or another preset"));
    }
}

}  // namespace
}  // namespace gouge
