#pragma once
// Named settings of the speed knobs (a scene's "accuracy": "fast" |
// "balanced" | "reference"; docs/accuracy.md). A preset only sets defaults:
// integration.c_dt (and dt, steps_per_collision) and fluid.n_f given in the
// scene win. What was measured for each is carried with it, so Info can say
// what a user is trading.
#include <string>
#include <vector>

namespace gouge {

struct AccuracyPreset {
    std::string name;
    double c_dt;          // dt = c_dt·sqrt(m_min/k_n)
    int n_f;              // fluid step every n_f DEM steps (wet scenes)
    std::string measured; // the frontier's measured errors and cost for it
};

const std::vector<AccuracyPreset>& accuracy_presets();
// nullptr when no preset has this name.
const AccuracyPreset* find_accuracy_preset(const std::string& name);

}  // namespace gouge
