#include "core/scene/accuracy_preset.h"

namespace gouge {

// Measured by `python -m gouge accuracy` (docs/accuracy.md, "The frontier"):
// errors against the reference over 8 packings each, ± the standard error of
// the difference; wet rows are the preset as a whole, dry rows its c_dt.
// Speed-ups by bench/knob_speeds.py. The wet loops and the low-permeability
// delay are not in yet, and what 8 packings cannot decide is said to be
// undecided rather than implied.
const std::vector<AccuracyPreset>& accuracy_presets() {
    static const std::vector<AccuracyPreset> presets = {
        {"reference", 0.05, 1,
         "the battery's reference setting (c_dt 0.05, n_f 1): halving c_dt again (0.025) moves no steady or "
         "loop observable beyond its standard error, dry or wet (e.g. dry V within 2.1 +- 2.2 %, "
         "mu_static 0.005 +- 0.012, mu_kinetic 0.005 +- 0.0035; 8 packings; docs/accuracy.md)"},
        {"balanced", 0.1, 2,
         "2.3x the reference's simulated time per wall second on a wet 600-grain layer (1.86x sliding dry); "
         "against the reference: sliding velocity within 1.5 +- 2.3 % dry and 1.7 +- 0.6 % wet, mu_kinetic "
         "0.0013 +- 0.0036, mu_static 0.011 +- 0.012 and the pressure step's half rise 4.1 +- 6.2 % (these "
         "two undecided at 8 packings); wet loops not yet measured (docs/accuracy.md)"},
        {"fast", 0.2, 4,
         "4.3x the reference's simulated time per wall second on a wet sliding 600-grain layer, 5.2x at rest, "
         "3.0x sliding dry; against the reference: sliding velocity within 2.2 +- 2.6 % dry and 2.3 +- 3.8 % "
         "wet, mu_kinetic 0.0037 +- 0.0032, mu_static 0.0025 +- 0.012, the pressure step's half rise "
         "4.0 +- 6.1 % (undecided at 8 packings); wet loops not yet measured (docs/accuracy.md)"},
    };
    return presets;
}

const AccuracyPreset* find_accuracy_preset(const std::string& name) {
    for (const AccuracyPreset& p : accuracy_presets())
        if (p.name == name) return &p;
    return nullptr;
}

}  // namespace gouge
