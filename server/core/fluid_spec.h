#pragma once
// Pore-fluid parameters of a wet scene (SPEC §4). A dry scene has none.
#include <string>

namespace gouge {

struct FluidSpec {
    // Values are nondimensional inside the core (see docs/fluid.md for the scales).
    double beta = 1.0e1;          // fluid compressibility [1/E]   (1e-9 1/Pa · 1e10 Pa)
    double eta = 1.0;             // placeholder, refined by the fluid model
    double k_c = 1.0e-3;          // permeability prefactor [d̄²]
    std::string permeability = "carman_kozeny";
    double spacing = 2.0;         // grid spacing Delta [d̄]
    std::string solver = "implicit";
    int n_f = 1;                  // fluid step every n_f DEM steps
    double p_initial = 0.0;       // initial uniform excess pressure [E]
};

}  // namespace gouge
