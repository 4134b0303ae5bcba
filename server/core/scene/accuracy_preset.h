#pragma once
// Named settings of the speed knobs (a scene's "accuracy": "fast" |
// "balanced" | "reference"; docs/accuracy.md). A preset sets
// integration.c_dt and fluid.n_f; a scene that also gives another step (c_dt,
// dt, steps_per_collision) or n_f is refused (parse_scene). What was measured
// for each is carried with it, so Info can say what a user is trading.
#include <string>
#include <vector>

namespace gouge {

struct Scene;

struct AccuracyPreset {
    std::string name;
    double c_dt;          // dt = c_dt·sqrt(m_min/k_n)
    int n_f;              // fluid step every n_f DEM steps (wet scenes)
    std::string measured; // the frontier's measured errors and cost for it
};

const std::vector<AccuracyPreset>& accuracy_presets();
// nullptr when no preset has this name.
const AccuracyPreset* find_accuracy_preset(const std::string& name);

// Which preset a scene's time knobs in force are, named or not: its c_dt,
// and on a wet scene its n_f too. The presets were measured with the coupled
// fluid model, the central coupling on wall rows; on another form their
// measured errors are not claimed.
struct PresetMatch {
    const AccuracyPreset* preset = nullptr;  // nullptr: the knobs are no preset's
    bool measured_here = false;              // its measurements apply to this scene's form
    // One line for a person: the knobs in force and what they are, e.g.
    // "c_dt 0.2 (dt 0.143 t0), n_f 4, central coupling: the fast preset's".
    std::string summary;
};
PresetMatch match_accuracy_preset(const Scene& scene);

}  // namespace gouge
