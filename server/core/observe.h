#pragma once
// Observables of SPEC §5, with one definition used everywhere.
//
// Geometry: the bottom wall row's centres lie on z = z_b, the top wall row's on
// z = Z (the body position). The layer thickness is h = Z − z_b − d̄: the gap
// between the wall faces, taken half a mean diameter inside each row.
#include <vector>

#include "core/world.h"

namespace gouge {

struct Observables {
    long step = 0;
    double time = 0;              // [t0]
    double tau = 0, sigma_n = 0, p_inj = 0;  // applied loads [E]
    double sigma_eff = 0;         // sigma_n − p_inj [E]
    double mu = 0;                // apparent friction tau / sigma_eff
    double velocity = 0;          // top-wall velocity along x [d̄/t0]
    double velocity_z = 0;        // top-wall velocity along z [d̄/t0]
    double slip = 0;              // top-wall x displacement since the reference [d̄]
    double dilation = 0;          // top-wall z displacement since the reference [d̄]
    double thickness = 0;         // h [d̄]
    double shear_rate = 0;        // velocity / h [1/t0]
    double porosity = 0;          // 2D porosity of the layer: 1 − grain area / (l·h)
    double coordination = 0;      // contacts per interior grain
    double coordination_no_rattlers = 0;  // same, rattlers (fewer than 2 contacts) removed
    double rattler_fraction = 0;
    double kinetic_energy = 0;    // interior grains (translation + rotation) + top wall [E·d̄³]
    double wall_contact_fx = 0, wall_contact_fz = 0;  // contact force on the top wall [E·d̄²]
    // Pore fluid (wet scenes; all zero for a dry one).
    double mean_pressure = 0;     // area-weighted excess pore pressure [E]
    double top_pressure = 0;      // excess pore pressure at the top wall face [E]
    double bottom_flux = 0;       // Darcy flux into the layer through the bottom [d̄/t0]
    double diffusivity = 0;       // hydraulic diffusivity of the current state [d̄²/t0]
    double diffusion_time = 0;    // 4h²/(pi²·D) [t0]
    double clamped_porosity_nodes = 0;  // grid nodes at a porosity clamp bound (permeability.h)
};

// The coordination pass (coordination, coordination_no_rattlers,
// rattler_fraction) reads every neighbour pair, about half a step's work; a
// caller that does not need it skips it and gets NaN in those fields.
enum class ContactCount { measured, skipped };
Observables observe(const World& world, ContactCount contacts = ContactCount::measured);

struct DepthProfiles {
    std::vector<double> z;           // bin centres, height above the bottom wall face [d̄]
    std::vector<double> velocity_x;  // mass-weighted mean v_x of grains centred in the bin [d̄/t0]
    std::vector<double> shear_rate;  // d v_x / dz by central differences [1/t0]
    std::vector<double> porosity;    // 1 − area of grains centred in the bin / bin area
    std::vector<double> pressure;    // excess pore pressure at the bin centre [E]; empty when dry
};

DepthProfiles depth_profiles(const World& world, int bins);

// Elastic energy stored in the contact springs, 1/2·k_n·delta² + 1/2·k_t·xi².
double elastic_energy(const World& world);

}  // namespace gouge
