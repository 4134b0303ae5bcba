#pragma once
// Checks for what may change while a world runs (the service's set_loads),
// with the same ranges as a scene's load section, so that a bad request is
// refused with a message instead of running into an opened layer or an
// unstable fluid step. Pure functions: nothing is changed or printed.
#include <optional>
#include <string>

#include "core/scene.h"
#include "core/walls.h"

namespace gouge {

class World;

// std::nullopt if `loads` may be applied to a world of `scene`; otherwise a
// message naming the field ("load.p_inj"), its value and the allowed range,
// in the scene's units (Pa for a scene written in SI):
//   sigma_n in (0, 0.1 E], |tau| ≤ sigma_n, p_inj in [0, 10·sigma_n] and 0 for
//   a dry scene, p_inj < sigma_n unless fluid.allow_opening.
std::optional<std::string> check_loads(const Scene& scene, const Loads& loads);

// std::nullopt unless the world uses the explicit fluid solver and its next
// fluid step n_f·dt exceeds the stability limit of its current state (the
// step would throw); then a message with both values.
std::optional<std::string> check_fluid_step(const World& world);

}  // namespace gouge
