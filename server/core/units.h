#pragma once
// The unit system of the core (SPEC §1). Everything inside the core is
// nondimensional: length d̄ (mean grain diameter), mass m̄ = rho_s·pi·d̄³/6
// (mass of a mean grain) and stress E (grain Young's modulus). A Units value
// holds the SI size of those three so that inputs and outputs can be converted
// once, at the edge.
#include <cmath>

namespace gouge {

struct Units {
    double d_mean_m = 0.01;       // mean grain diameter d̄ [m]
    double E_pa = 1.0e10;         // grain Young's modulus E [Pa]
    double rho_s_kg_m3 = 2640.0;  // grain density rho_s [kg/m³]

    double length_m() const { return d_mean_m; }
    double mass_kg() const { return rho_s_kg_m3 * M_PI * d_mean_m * d_mean_m * d_mean_m / 6.0; }
    double stress_pa() const { return E_pa; }
    // t0 = d̄·sqrt(pi·rho_s/(6E)) = sqrt(m̄/(E·d̄))
    double time_s() const { return d_mean_m * std::sqrt(M_PI * rho_s_kg_m3 / (6.0 * E_pa)); }
    double velocity_m_s() const { return length_m() / time_s(); }
    // Force unit E·d̄² (a stress acting on the d̄ × d̄ face of the monolayer).
    double force_n() const { return E_pa * d_mean_m * d_mean_m; }
    double energy_j() const { return force_n() * d_mean_m; }
};

}  // namespace gouge
