#include "core/fluid/permeability.h"

#include <algorithm>

namespace gouge {

namespace {
double carman_kozeny(double phi, double, double k_c) {
    return k_c * phi * phi * phi / ((1.0 - phi) * (1.0 - phi));
}
// The law as printed in the reference study, on the 2D porosity.
double reference_printed(double, double phi2, double k_c) {
    const double a = 1.0 + 2.0 * phi2;
    return k_c * a * a / ((1.0 - phi2) * (1.0 - phi2));
}
double constant(double, double, double k_c) { return k_c; }

// The one table of laws (first row is the default).
const PermeabilityLaw kLaws[] = {
    {"carman_kozeny", carman_kozeny, "k_c·phi³/(1−phi)² on the mapped 3D porosity"},
    {"reference_printed", reference_printed, "k_c·(1+2·phi2)²/(1−phi2)² on the 2D porosity"},
    {"constant", constant, "k_c"},
};
}  // namespace

const PermeabilityLaw* find_permeability_law(const std::string& name) {
    for (const auto& law : kLaws)
        if (name == law.name) return &law;
    return nullptr;
}

std::string permeability_law_names() {
    std::string names;
    for (const auto& law : kLaws) names += (names.empty() ? "" : ", ") + std::string(law.name);
    return names;
}

int permeability_law_count() { return static_cast<int>(sizeof kLaws / sizeof kLaws[0]); }
const PermeabilityLaw& permeability_law(int index) { return kLaws[index]; }

double max_k_over_phi(const PermeabilityLaw& law, double k_c) {
    // Sampled along the equal-grain relation phi = (1 + 2·phi2)/3 over the whole
    // clamp range of phi2 (the runtime check in the solver is exact).
    double worst = 0.0;
    const int n = 400;
    for (int b = 0; b <= n; ++b) {
        const double phi2 = kPhi2Min + (kPhi2Max - kPhi2Min) * b / n;
        const double phi = std::clamp((1.0 + 2.0 * phi2) / 3.0, kPhiMin, kPhiMax);
        worst = std::max(worst, law.k(phi, phi2, k_c) / phi);
    }
    return worst;
}

}  // namespace gouge
