#pragma once
// Strict reading of one JSON object of a scene: every key is looked up with
// its type and allowed range, and finish() refuses any key nobody asked for.
// Errors name the full key path ("grains.interior"), the value and the rule.
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "core/scene/scene.h"

namespace gouge {

class SceneReader {
public:
    SceneReader(const nlohmann::json& object, std::string path);

    bool has(const std::string& key) const;
    // A real number in [lo, hi] (bounds included unless open_lo / open_hi).
    double number(const std::string& key, double fallback, double lo, double hi,
                  bool open_lo = false, bool open_hi = false);
    long integer(const std::string& key, long fallback, long lo, long hi);
    std::string text(const std::string& key, const std::string& fallback,
                     const std::set<std::string>& allowed);
    std::string free_text(const std::string& key, const std::string& fallback);
    bool flag(const std::string& key, bool fallback);
    // Marks a key as known without reading it (read elsewhere, or an alternative).
    void accept(const std::string& key) { read_.insert(key); }
    // A nested object; absent gives an empty object.
    SceneReader section(const std::string& key);
    // Refuses keys that were never read.
    void finish() const;

    std::string key_path(const std::string& key) const;
    static std::string describe(const nlohmann::json& value);

private:
    const nlohmann::json& object_;
    std::string path_;
    std::set<std::string> read_;
    std::set<std::string> known_;
};

// Fills a FluidSpec from the "fluid" section (scene units already resolved).
// `recorded`: the scene comes from a state or run file, whose missing keys of
// the coupling's form mean the central one (FluidSpec::central_form).
FluidSpec read_fluid_spec(SceneReader& reader, const Units& units, bool si, bool recorded);
nlohmann::json fluid_spec_to_json(const FluidSpec& spec);
// Completes and checks a wet scene once all of it is read: p_initial defaults
// to load.p_inj; P_inj and p_initial against sigma_n; the explicit scheme's
// stability limit.
void finish_fluid_spec(Scene& scene);

}  // namespace gouge
