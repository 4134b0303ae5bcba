#include "core/scene/accuracy_preset.h"

#include <cmath>
#include <sstream>

#include "core/scene/scene.h"

namespace gouge {

// Measured by `python -m gouge accuracy` (docs/accuracy.md, "The frontier"
// and "Presets"): errors against the reference, ± the standard error of the
// difference, over 8 packings a setting (24 on the wet loop); wet rows are
// the preset as a whole, dry rows its c_dt. Speed-ups by
// bench/knob_speeds.py. What the ensembles cannot decide is said to be
// undecided rather than implied.
const std::vector<AccuracyPreset>& accuracy_presets() {
    static const std::vector<AccuracyPreset> presets = {
        {"reference", 0.05, 1,
         "the battery's reference setting (c_dt 0.05, n_f 1): halving c_dt again (0.025) moves no steady or "
         "loop observable beyond its standard error, dry or wet (e.g. dry V within 2.1 +- 2.2 %, "
         "mu_static 0.005 +- 0.012, mu_kinetic 0.005 +- 0.0035; 8 packings); the failure delay spreads by "
         "49-70 % of its mean from packing to packing, so one run's delay is a sample, not a measurement "
         "(docs/accuracy.md)"},
        {"balanced", 0.1, 2,
         "2.3x the reference's simulated time per wall second on a wet 600-grain layer (1.86x sliding dry); "
         "against the reference: sliding velocity within 1.5 +- 2.3 % dry and 1.7 +- 0.6 % wet; wet loop "
         "(24 packings) mu_kinetic 0.0015 +- 0.0016, mu_static 0.0043 +- 0.0066, failure delay 3.5 +- 14 %; "
         "dry loop mu_kinetic 0.0013 +- 0.0036; undecided: mu_static within 0.01, the pressure step's half "
         "rise (4.1 +- 6.2 %) and the low-permeability delay (20 +- 31 %) (docs/accuracy.md)"},
        {"fast", 0.2, 4,
         "4.3x the reference's simulated time per wall second on a wet sliding 600-grain layer, 5.2x at rest, "
         "3.0x sliding dry; against the reference: sliding velocity within 2.2 +- 2.6 % dry and 2.3 +- 3.8 % "
         "wet; wet loop (24 packings) mu_kinetic 0.0002 +- 0.0016, mu_static 0.0011 +- 0.0073, branch-3 "
         "lambda 3.5 +- 4.9 %; dry loop mu_kinetic 0.0037 +- 0.0032, mu_static 0.0025 +- 0.012; undecided: "
         "the pressure step's half rise (4.0 +- 6.1 %) and the failure delay (wet loop +25 +- 18 %, low "
         "permeability 0.4 +- 28 %) (docs/accuracy.md)"},
    };
    return presets;
}

const AccuracyPreset* find_accuracy_preset(const std::string& name) {
    for (const AccuracyPreset& p : accuracy_presets())
        if (p.name == name) return &p;
    return nullptr;
}

PresetMatch match_accuracy_preset(const Scene& s) {
    PresetMatch m;
    const bool wet = s.fluid.has_value();
    for (const AccuracyPreset& p : accuracy_presets())
        if (std::abs(s.integration.c_dt - p.c_dt) <= 1e-9 * p.c_dt && (!wet || s.fluid->n_f == p.n_f)) m.preset = &p;
    // The form of the battery's wet members (docs/accuracy.md, "Presets").
    const bool measured_form = !wet || (s.fluid->model == "coupled" && s.fluid->coupling == "central" &&
                                        s.fluid->grid == "wall_rows");
    m.measured_here = m.preset && measured_form;
    std::ostringstream out;
    out.precision(4);
    out << "c_dt " << s.integration.c_dt << " (dt " << s.dt() << " t0)";
    if (wet) out << ", n_f " << s.fluid->n_f << ", " << s.fluid->model << " model, " << s.fluid->coupling
                 << " coupling on " << (s.fluid->grid == "cells" ? "cells" : "wall rows");
    if (!m.preset) {
        out << ": no preset's time knobs";
    } else {
        out << ": the " << m.preset->name << " preset's" << (s.accuracy == m.preset->name ? " (named by the scene)" : "");
        if (!m.measured_here)
            out << "; its errors were measured with the coupled model, central coupling on wall rows, "
                   "not with this form";
    }
    m.summary = out.str();
    return m;
}

}  // namespace gouge
