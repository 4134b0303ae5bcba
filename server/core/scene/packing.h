#pragma once
// Preparation of a dense static packing under sigma_n (SPEC §3): grains laid
// out loosely on a lattice between the two wall rows, then compacted by the
// top wall under sigma_n with viscous damping, then relaxed without it.
#include <functional>
#include <string>

#include "core/world.h"

namespace gouge {

// The loose initial layout: wall rows and interior grains on a hexagonal
// lattice with no overlaps, small random velocities.
World lay_out_layer(const Scene& scene);

struct PreparationReport {
    long steps = 0;
    double kinetic_energy_per_grain = 0;  // at the end [E·d̄³]
    double porosity = 0;
    double thickness = 0;                 // [d̄]
};

// Compacts `world` under its scene's sigma_n (tau = 0) until static. Calls
// `progress(steps_done, kinetic_energy_per_grain)` every few thousand steps.
// Throws std::runtime_error if the layer is not static after max_steps.
PreparationReport compact(World& world,
                          const std::function<void(long, double)>& progress = nullptr);

// lay_out_layer + compact, then the scene's initial loads applied; slip and
// dilation are measured from the prepared state.
World prepare_layer(const Scene& scene, PreparationReport* report = nullptr,
                    const std::function<void(long, double)>& progress = nullptr);

// Applies the scene's loads to a compacted world and sets the reference state.
void start_experiment(World& world);

}  // namespace gouge
