#pragma once
// The fluid model a scene asks for, as the step's Coupling: the one place
// that names every model (coupling.h says what a model implements).
#include <memory>

#include "core/fluid/coupling.h"

namespace gouge {

// None for a dry scene; a model with a state of its own continues from
// `restored` when that holds one.
std::unique_ptr<Coupling> make_coupling(const Scene& scene, const Grains& grains, const TopWall& wall,
                                        double box_length, const FluidState& restored);

}  // namespace gouge
