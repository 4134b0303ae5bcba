#pragma once
// Permeability laws k(phi) by name (SPEC §4). One table maps each scene name
// to its function: adding a law means adding one row in permeability.cpp.
#include <string>

namespace gouge {

// k [d̄²] from the mapped 3D porosity phi, the 2D porosity phi2 and the prefactor k_c [d̄²].
using PermeabilityFunction = double (*)(double phi, double phi2, double k_c);

struct PermeabilityLaw {
    const char* name;
    PermeabilityFunction k;
    const char* formula;  // for messages and docs
};

// The law of that name, or nullptr.
const PermeabilityLaw* find_permeability_law(const std::string& name);
// All names, comma-separated (for messages), and as a count/array for validation.
std::string permeability_law_names();
int permeability_law_count();
const PermeabilityLaw& permeability_law(int index);

// Porosities are clamped into these bounds before any law is evaluated, so that
// k stays finite (CK diverges at phi -> 1) and 1/(1-phi) in the grain force too.
constexpr double kPhiMin = 0.05;
constexpr double kPhiMax = 0.95;
constexpr double kPhi2Min = 0.0;
constexpr double kPhi2Max = 0.95;

// True when a node's porosities sit at a clamp bound (std::clamp returns the
// bound itself, so equality is exact).
inline bool porosity_clamped(double phi, double phi2) {
    return phi == kPhiMin || phi == kPhiMax || phi2 == kPhi2Min || phi2 == kPhi2Max;
}

// Largest k/phi a law can give inside the clamp bounds (used for the explicit
// scheme's stability check at scene load, where the porosity is not known yet).
double max_k_over_phi(const PermeabilityLaw& law, double k_c);

// Harmonic mean of two face-adjacent node permeabilities (series flow).
inline double face_permeability(double k1, double k2) {
    const double s = k1 + k2;
    return s > 0 ? 2.0 * k1 * k2 / s : 0.0;
}

}  // namespace gouge
