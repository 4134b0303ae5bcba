// Scene validation: every bad value is refused at load time with a
// SceneError naming the key, the value and the rule.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/grains/contact_law.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/scene/scene.h"

namespace gouge {
namespace {

using ::testing::HasSubstr;

// Parses `json`, expecting a SceneError for `key` whose message contains
// every fragment.
void expect_refused(const std::string& json, const std::string& key,
                    const std::vector<std::string>& fragments) {
    try {
        parse_scene(json);
        ADD_FAILURE() << "accepted: " << json;
    } catch (const SceneError& e) {
        EXPECT_EQ(e.key(), key) << e.what();
        EXPECT_THAT(e.what(), HasSubstr("'" + key + "'"));
        for (const auto& fragment : fragments) EXPECT_THAT(e.what(), HasSubstr(fragment)) << json;
    }
}

TEST(SceneValidation, WrongType) {
    expect_refused(R"({"grains": {"interior": "many"}})", "grains.interior",
                   {"\"many\"", "expected an integer from 2 to"});
    expect_refused(R"({"grains": {"interior": 100.5}})", "grains.interior",
                   {"100.5", "an integer"});
    expect_refused(R"({"contact": {"mu_g": [0.5]}})", "contact.mu_g",
                   {"[0.5]", "expected a finite number"});
    expect_refused(R"({"contact": {"gamma_n": true}})", "contact.gamma_n",
                   {"true", "a finite number"});
    expect_refused(R"({"name": 3})", "name", {"3", "expected a string"});
    expect_refused(R"({"grains": 5})", "grains", {"5", "expected a JSON object"});
    expect_refused(R"({"units": {"system": "imperial"}})", "units.system",
                   {"\"imperial\"", "one of: SI, nondimensional"});
    expect_refused(R"({"fluid": {"coupling": "staggered"}})", "fluid.coupling",
                   {"\"staggered\"", "one of: central, compact"});
}

TEST(SceneValidation, UnknownKeys) {
    expect_refused(R"({"grian": {}})", "grian", {"unknown key", "allowed here:", "grains"});
    expect_refused(R"({"grains": {"intrior": 100}})", "grains.intrior",
                   {"100", "unknown key", "interior"});
    expect_refused(R"({"contact": {"mu": 0.5}})", "contact.mu", {"unknown key", "mu_g"});
}

TEST(SceneValidation, OutOfRange) {
    expect_refused(R"({"load": {"sigma_n": -1e-3}})", "load.sigma_n", {"-0.001", "> 0"});
    expect_refused(R"({"load": {"sigma_n": 0}})", "load.sigma_n", {"0", "> 0"});
    expect_refused(R"({"contact": {"mu_g": -0.1}})", "contact.mu_g", {"-0.1", ">= 0"});
    expect_refused(R"({"grains": {"interior": -5}})", "grains.interior", {"-5", "from 2 to"});
    expect_refused(R"({"grains": {"aspect": 5}})", "grains.aspect", {"5", ">= 0.4 and <= 4"});
    expect_refused(R"({"load": {"tau_over_sigma_n": 1.5}})", "load.tau_over_sigma_n",
                   {"1.5", "<= 1"});
    expect_refused(R"({"load": {"p_inj": 1e-4}})", "load.p_inj", {"dry scene"});
}

TEST(SceneValidation, NonFiniteNumbers) {
    // JSON has no NaN or inf literal. 1e999 overflows a double: the JSON
    // reader refuses it rather than reading inf, and the error must still
    // name the key (nested or not) and the number. A string "NaN" is a wrong type.
    expect_refused(R"({"load": {"sigma_n": 1e999}})", "load.sigma_n",
                   {"= 1e999", "a finite number"});
    expect_refused(R"({"grains": {"interior": 300}, "contact": {"mu_g": -1e999}})", "contact.mu_g",
                   {"= -1e999", "a finite number"});
    expect_refused(R"({"name": "x", "preparation": {"damping": 0.1, "ke_per_grain": 1e999}})",
                   "preparation.ke_per_grain", {"1e999", "a finite number"});
    expect_refused(R"({"load": {"sigma_n": 1e-3}, "name": 1e999})", "name", {"1e999"});
    expect_refused(R"({"load": {"sigma_n": "NaN"}})", "load.sigma_n",
                   {"\"NaN\"", "a finite number"});
}

TEST(SceneValidation, TimeStepAtOrAboveStabilityLimit) {
    const Scene defaults = parse_scene("{}");
    const double limit = defaults.c_dt_limit();
    // The limit of the default law (gamma_n 0.5, k_t/k_n 0.5) is the normal one
    // of a chain of the smallest grains, sqrt(1 + 1/8) − 1/sqrt(8) = 1/sqrt(2)
    // exactly; closed form to rounding.
    EXPECT_NEAR(limit, std::sqrt(0.5), 1e-15);
    char at[64], above[64], below[64];
    std::snprintf(at, sizeof at, R"({"integration": {"c_dt": %.17g}})", limit);
    std::snprintf(above, sizeof above, R"({"integration": {"c_dt": %.17g}})", 1.5 * limit);
    std::snprintf(below, sizeof below, R"({"integration": {"c_dt": %.17g}})", 0.999 * limit);
    expect_refused(at, "integration.c_dt", {"at or above", "stability limit", "c_dt < 0.707"});
    expect_refused(above, "integration.c_dt", {"1.06", "stability limit"});
    EXPECT_NEAR(parse_scene(below).integration.c_dt, 0.999 * limit, 1e-15);
    // The tangential limit takes over for a stiff tangential spring, and dt
    // given in time units is checked the same way.
    const Scene stiff = parse_scene(R"({"contact": {"kt_over_kn": 2.0, "gamma_n": 0.5}})");
    EXPECT_NEAR(stiff.c_dt_limit(), std::sqrt(2.0 / 14.0), 1e-15);
    expect_refused(R"({"integration": {"dt": 1.0}})", "integration.dt", {"1.0", "stability limit"});
    expect_refused(R"({"integration": {"dt": 0.05, "c_dt": 0.1}})", "integration.dt", {"not both"});
    // Steps per binary collision of the smallest grains, the DEM rule of thumb:
    // 50 gives dt = t_c/50 exactly; one step per collision is past the limit.
    const Scene by_collision = parse_scene(R"({"integration": {"steps_per_collision": 50}})");
    const double t_c = binary_contact_time(1.0, 0.5, 0.5 * by_collision.m_min());
    EXPECT_NEAR(by_collision.dt(), t_c / 50, 1e-15 * t_c);
    expect_refused(R"({"integration": {"steps_per_collision": 1}})", "integration.steps_per_collision",
                   {"steps per collision", "stability limit"});
    expect_refused(R"({"integration": {"steps_per_collision": 50, "c_dt": 0.1}})",
                   "integration.steps_per_collision", {"not both"});
    // Threads: an integer from 1 to 256 (the value and the range in the message).
    expect_refused(R"({"integration": {"threads": 0}})", "integration.threads", {"0", "from 1 to 256"});
    expect_refused(R"({"integration": {"threads": 257}})", "integration.threads", {"257", "from 1 to 256"});
    expect_refused(R"({"integration": {"threads": 2.5}})", "integration.threads", {"2.5", "integer"});
    expect_refused(R"({"integration": {"threads": "2"}})", "integration.threads", {"integer"});
    EXPECT_EQ(parse_scene(R"({"integration": {"threads": 1}})").integration.threads, 1);
    EXPECT_EQ(parse_scene("{}").integration.threads, 0);
}

TEST(SceneValidation, BoxTooSmall) {
    // 10 grains at aspect 4: l = 6.2 d̄, h = 1.55 d̄, less than two rows of the largest grains.
    expect_refused(R"({"grains": {"interior": 10, "aspect": 4}})", "grains.interior",
                   {"10", "less than two grain rows"});
    // 20 grains at aspect 0.4: l = 2.8 d̄ cannot hold 3 neighbour cells.
    expect_refused(R"({"grains": {"interior": 20, "aspect": 0.4}})", "grains.interior",
                   {"20", "3 neighbour cells"});
}

TEST(SceneValidation, InvalidJson) {
    expect_refused("{", "<scene>", {"not valid JSON"});
    expect_refused(R"({"grains": {"interior": 100,}})", "<scene>", {"not valid JSON"});
    expect_refused("[1, 2]", "<scene>", {"expected a JSON object"});
}

TEST(SceneValidation, BuiltinScenesParse) {
    // Every name builtin_scene_names() lists ("a, b, ..., and each dry-*/wet-*
    // with -sliding"), and the -sliding form of every dry-*/wet-* one.
    std::vector<std::string> names;
    std::string list = builtin_scene_names();
    list = list.substr(0, list.find(", and each"));
    for (std::size_t start = 0; start <= list.size();) {
        const std::size_t comma = std::min(list.find(", ", start), list.size());
        const std::string name = list.substr(start, comma - start);
        names.push_back(name);
        if (name.rfind("dry-", 0) == 0 || name.rfind("wet-", 0) == 0)
            names.push_back(name + "-sliding");
        start = comma + 2;
    }
    ASSERT_GE(names.size(), 9u) << builtin_scene_names();
    for (const auto& name : names) {
        const auto json = builtin_scene_json(name);
        ASSERT_TRUE(json.has_value()) << name;
        const Scene s = parse_scene(*json);
        EXPECT_EQ(s.name, name);
        EXPECT_LT(s.integration.c_dt, s.c_dt_limit()) << name;
        // The scene's own text form parses back to the same scene.
        EXPECT_EQ(scene_to_json(parse_scene(scene_to_json(s))), scene_to_json(s)) << name;
    }
    EXPECT_FALSE(builtin_scene_json("dry-2k").has_value());
    // The benchmark scenes give restitution 0.7, converted with the textbook
    // relation (docs/contact-law.md): gamma_n = −2 ln e / sqrt(pi² + ln² e).
    const Scene bench = parse_scene(*builtin_scene_json("dry-4k"));
    const double log_e = std::log(0.7);
    EXPECT_NEAR(bench.contact.gamma_n, -2 * log_e / std::sqrt(M_PI * M_PI + log_e * log_e), 1e-15);
    EXPECT_NEAR(bench.contact.gamma_n, 0.2256, 5e-5);
    EXPECT_NEAR(bench.dt(), 0.04, 1e-15);
    EXPECT_NEAR(bench.load.tau, 0.2e-3, 1e-18);
    EXPECT_NEAR(parse_scene(*builtin_scene_json("dry-4k-sliding")).load.tau, 0.35e-3, 1e-18);
}

TEST(SceneValidation, SiSceneConverts) {
    const Scene s = parse_scene(
        R"({"units": {"system": "SI", "E": 1e10, "d_mean": 0.01, "rho_s": 2640},
            "load": {"sigma_n": 1e7, "tau": 2.5e6}})");
    EXPECT_TRUE(s.written_in_si);
    // Stresses in units of E: 1e7 Pa / 1e10 Pa. Relative 1e-15: one division.
    EXPECT_NEAR(s.load.sigma_n, 1e-3, 1e-18);
    EXPECT_NEAR(s.load.tau, 2.5e-4, 1e-18);
    // t0 = d̄·sqrt(pi·rho_s/(6E)) = 3.7e-6 s (SPEC §1).
    EXPECT_NEAR(s.units.time_s(), 0.01 * std::sqrt(M_PI * 2640 / 6e10), 1e-20);
    EXPECT_NEAR(s.units.time_s(), 3.7e-6, 0.05e-6);
    // A time step in seconds converts through t0.
    const Scene timed = parse_scene(R"({"units": {"system": "SI"}, "integration": {"dt": 1e-7}})");
    EXPECT_NEAR(timed.dt(), 1e-7 / timed.units.time_s(), 1e-15);
    // An SI stress above the allowed 0.1 E is refused in Pa.
    expect_refused(R"({"units": {"system": "SI"}, "load": {"sigma_n": 2e9}})", "load.sigma_n",
                   {"2000000000", "<= 1e+09"});
}

}  // namespace
}  // namespace gouge
