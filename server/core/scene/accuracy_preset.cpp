#include "core/scene/accuracy_preset.h"

namespace gouge {

// Measured by `python -m gouge accuracy` (docs/accuracy.md), errors against
// the reference over 8 packings each, ± the standard error of the difference.
// The loops, the wet members and the fluid interval are not in yet; the text
// says so rather than implying them.
const std::vector<AccuracyPreset>& accuracy_presets() {
    static const std::vector<AccuracyPreset> presets = {
        {"reference", 0.05, 1,
         "the battery's reference setting (c_dt 0.05, n_f 1): halving c_dt again (0.025) moves the dry "
         "sliding velocity by at most 2.1 ± 2.2 % and the porosity by at most 0.0006 ± 0.0011 "
         "(steady-dry, 8 packings; docs/accuracy.md)"},
        {"balanced", 0.1, 2,
         "twice the reference's time step: dry sliding velocity within 1.5 ± 2.3 %, porosity within "
         "0.0006 ± 0.0007 of the reference (steady-dry, 8 packings); 2.3x the reference's simulated time per "
         "wall second on a wet 600-grain layer, 1.8x sliding dry; loops, wet members and n_f 2 not yet on the "
         "frontier (docs/accuracy.md)"},
        {"fast", 0.2, 4,
         "4 times the reference's time step: dry sliding velocity within 2.2 ± 2.6 %, porosity within "
         "0.0009 ± 0.0010 of the reference (steady-dry, 8 packings); 4.3x the reference's simulated time per "
         "wall second on a wet 600-grain layer, 3.0x sliding dry; loops, wet members and n_f 4 not yet on the "
         "frontier (docs/accuracy.md)"},
    };
    return presets;
}

const AccuracyPreset* find_accuracy_preset(const std::string& name) {
    for (const AccuracyPreset& p : accuracy_presets())
        if (p.name == name) return &p;
    return nullptr;
}

}  // namespace gouge
