#pragma once
// Preparation of a dense static packing under sigma_n (SPEC §3): grains laid
// out loosely on a lattice between the two wall rows, then compacted by the
// top wall under sigma_n with viscous damping, then relaxed without it.
#include <functional>
#include <stdexcept>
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

// Where a preparation is, for a progress line and for a caller that wants to
// stop it: the callback runs after every step, so a large layer is heard from
// and can be stopped within one step.
struct PreparationProgress {
    const char* stage = "";                // "growing", "compacting" or "relaxing"
    long steps = 0;                        // steps done so far
    double kinetic_energy_per_grain = -1;  // last measured, every 1000 steps [E·d̄³]; -1 before the first
    double ke_target = 0;                  // compaction ends below this [E·d̄³]
};
using PreparationCallback = std::function<void(const PreparationProgress&)>;

// Thrown by a progress callback to abandon a preparation (a signal, a Stop):
// the preparation unwinds, nothing is left half-made.
class PreparationCancelled : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Compacts `world` under its scene's sigma_n (tau = 0) until static, calling
// `progress` after every step. Throws std::runtime_error if the layer is not
// static after max_steps, and whatever `progress` throws.
PreparationReport compact(World& world, const PreparationCallback& progress = nullptr);

// lay_out_layer + compact, then the scene's initial loads applied; slip and
// dilation are measured from the prepared state.
World prepare_layer(const Scene& scene, PreparationReport* report = nullptr,
                    const PreparationCallback& progress = nullptr);

// Applies the scene's loads to a compacted world and sets the reference state.
void start_experiment(World& world);

}  // namespace gouge
