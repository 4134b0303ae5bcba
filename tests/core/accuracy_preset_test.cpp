// The "accuracy" presets: each sets the time knobs it names and nothing else;
// a scene that gives another value of them is refused by key, as is a preset
// a scene cannot use; the preset reported is the one the knobs in force are;
// and every preset starts from the same packing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "core/scene/accuracy_preset.h"
#include "core/preparation/packing.h"
#include "core/scene/scene.h"

namespace gouge {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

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

// The refusal names the key, the value as written and what to do.
void expect_refused(const std::string& scene, const std::string& key, const std::string& value) {
    try {
        parse_scene(scene);
        ADD_FAILURE() << scene << " was accepted";
    } catch (const SceneError& e) {
        EXPECT_EQ(e.key(), key) << e.what();
        EXPECT_THAT(e.what(), HasSubstr("'" + key + "' = " + value)) << e.what();
        EXPECT_THAT(e.what(), HasSubstr("given with \"accuracy\": \"fast\""));
        EXPECT_THAT(e.what(), HasSubstr("remove " + key + " to run at the preset"));
        EXPECT_THAT(e.what(), HasSubstr("or remove \"accuracy\""));
    }
}

TEST(AccuracyPreset, AnotherTimeKnobBesideItIsRefusedByName) {
    expect_refused(R"({"accuracy": "fast", "integration": {"c_dt": 0.07}})", "integration.c_dt", "0.07");
    expect_refused(R"({"accuracy": "fast", "integration": {"dt": 0.04}})", "integration.dt", "0.04");
    expect_refused(R"({"accuracy": "fast", "integration": {"steps_per_collision": 50}})",
                   "integration.steps_per_collision", "50");
    expect_refused(R"({"accuracy": "fast", "fluid": {"n_f": 3}})", "fluid.n_f", "3");
    // Every built-in scene but the defaults gives a time step: a preset on
    // one is refused, not silently overridden.
    for (const char* name : {"dry-4k", "dry-4k-sliding", "wet-1k"}) {
        nlohmann::json j = nlohmann::json::parse(*builtin_scene_json(name));
        j["accuracy"] = "fast";
        expect_refused(j.dump(), "integration.dt", "0.04");
    }
}

TEST(AccuracyPreset, TheSameValueBesideItIsNoConflict) {
    const Scene s = parse_scene(R"({"accuracy": "fast", "integration": {"c_dt": 0.2}, "fluid": {"n_f": 4}})");
    EXPECT_EQ(s.accuracy, "fast");
    EXPECT_EQ(s.integration.c_dt, 0.2);
    EXPECT_EQ(s.fluid->n_f, 4);
}

// A preset moves the time knobs and nothing else: the scene's other keys,
// the preparation's step among them, are those of the same scene without it.
TEST(AccuracyPreset, LeavesEveryOtherKeyAlone) {
    const std::string body = R"("grains": {"interior": 500, "seed": 4}, "contact": {"mu_g": 0.4},
        "integration": {"skin": 0.3}, "fluid": {"k_c": 1e-6, "spacing": 3})";
    for (const AccuracyPreset& p : accuracy_presets()) {
        nlohmann::json with = nlohmann::json::parse(scene_to_json(parse_scene("{\"accuracy\": \"" + p.name + "\", " + body + "}")));
        nlohmann::json without = nlohmann::json::parse(scene_to_json(parse_scene("{" + body + "}")));
        EXPECT_EQ(with["integration"]["c_dt"], p.c_dt);
        EXPECT_EQ(with["fluid"]["n_f"], p.n_f);
        for (nlohmann::json* j : {&with, &without}) {
            (*j)["integration"].erase("c_dt");
            (*j)["fluid"].erase("n_f");
            j->erase("accuracy");
        }
        EXPECT_EQ(with.dump(), without.dump()) << p.name;
    }
}

// Older builds recorded a preset beside the step that ran (the step won):
// such a state file still loads, with the step that ran and no preset.
TEST(AccuracyPreset, RecordedSceneKeepsTheKnobsThatRan) {
    const std::string recorded = R"({"accuracy": "fast", "integration": {"c_dt": 0.0559}, "fluid": {"n_f": 4}})";
    const Scene s = parse_recorded_scene(recorded);
    EXPECT_EQ(s.integration.c_dt, 0.0559);
    EXPECT_EQ(s.accuracy, "");
    EXPECT_EQ(match_accuracy_preset(s).preset, nullptr);
    EXPECT_THROW(parse_scene(recorded), SceneError);
}

TEST(AccuracyPreset, TheReportedPresetIsTheOneInForce) {
    // Named.
    PresetMatch m =
        match_accuracy_preset(parse_scene(R"({"accuracy": "balanced", "fluid": {"coupling": "central"}})"));
    ASSERT_NE(m.preset, nullptr);
    EXPECT_EQ(m.preset->name, "balanced");
    EXPECT_TRUE(m.measured_here);
    EXPECT_THAT(m.summary, HasSubstr("c_dt 0.1 "));
    EXPECT_THAT(m.summary, HasSubstr("n_f 2"));
    EXPECT_THAT(m.summary, HasSubstr("the balanced preset's (named by the scene)"));
    // On the default form (the compact coupling on cells) its errors were
    // not measured.
    const PresetMatch on_default = match_accuracy_preset(parse_scene(R"({"accuracy": "balanced", "fluid": {}})"));
    ASSERT_NE(on_default.preset, nullptr);
    EXPECT_FALSE(on_default.measured_here);
    EXPECT_THAT(on_default.summary, HasSubstr("not with this form"));
    // Not named, but its values.
    m = match_accuracy_preset(parse_scene(R"({"integration": {"c_dt": 0.2}, "fluid": {"n_f": 4}})"));
    ASSERT_NE(m.preset, nullptr);
    EXPECT_EQ(m.preset->name, "fast");
    EXPECT_THAT(m.summary, Not(HasSubstr("named")));
    // A dry scene is its c_dt.
    m = match_accuracy_preset(parse_scene(R"({"integration": {"c_dt": 0.05}})"));
    ASSERT_NE(m.preset, nullptr);
    EXPECT_EQ(m.preset->name, "reference");
    // fast's step with another n_f is no preset.
    m = match_accuracy_preset(parse_scene(R"({"integration": {"c_dt": 0.2}, "fluid": {"n_f": 1}})"));
    EXPECT_EQ(m.preset, nullptr);
    EXPECT_THAT(m.summary, HasSubstr("no preset's time knobs"));
    // The built-in benchmark step (dt 0.04) is none either.
    m = match_accuracy_preset(parse_scene(*builtin_scene_json("dry-4k")));
    EXPECT_EQ(m.preset, nullptr);
    // A preset on a form its errors were not measured on: named, not claimed.
    m = match_accuracy_preset(parse_scene(R"({"accuracy": "fast", "fluid": {"coupling": "compact"}})"));
    ASSERT_NE(m.preset, nullptr);
    EXPECT_FALSE(m.measured_here);
    EXPECT_THAT(m.summary, HasSubstr("compact coupling"));
    EXPECT_THAT(m.summary, HasSubstr("not with this form"));
}

// Presets are compared on one packing: the preparation hash, and the
// prepared grains themselves, do not depend on the time knobs.
TEST(AccuracyPreset, EveryPresetStartsFromTheSamePacking) {
    const std::string body = R"("grains": {"interior": 200, "seed": 5}, "fluid": {"k_c": 1e-6})";
    const Scene plain = parse_scene("{" + body + "}");
    const Scene by_dt = parse_scene(R"({"integration": {"dt": 0.02}, )" + body + "}");
    EXPECT_EQ(preparation_hash(by_dt), preparation_hash(plain));
    const WorldState reference = prepare_layer(plain).export_state();
    for (const AccuracyPreset& p : accuracy_presets()) {
        const Scene s = parse_scene("{\"accuracy\": \"" + p.name + "\", " + body + "}");
        EXPECT_EQ(preparation_hash(s), preparation_hash(plain)) << p.name;
        const WorldState prepared = prepare_layer(s).export_state();
        ASSERT_EQ(prepared.grains.size(), reference.grains.size());
        EXPECT_EQ(prepared.grains.x, reference.grains.x) << p.name;
        EXPECT_EQ(prepared.grains.z, reference.grains.z) << p.name;
    }
    // What does determine the packing still counts.
    EXPECT_NE(preparation_hash(parse_scene(R"({"grains": {"interior": 200, "seed": 6}})")), preparation_hash(plain));
    EXPECT_NE(preparation_hash(parse_scene(R"({"grains": {"interior": 200, "seed": 5}, "preparation": {"c_dt": 0.05}})")),
              preparation_hash(plain));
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
