#pragma once
// Checks for what may change while a world runs (the service's set_loads),
// with the same ranges as a scene's load section, so that a bad request is
// refused with a message instead of running into an opened layer or an
// unstable fluid step. Pure functions: nothing is changed or printed.
#include <optional>
#include <string>

#include "core/scene/scene.h"
#include "core/grains/walls.h"

namespace gouge {

class World;

// Why a set of loads may not be applied: the load ("sigma_n", "tau" or
// "p_inj"), its value [E] and the rule, with numbers in the unit asked for.
struct LoadRefusal {
    std::string load;
    double value = 0;
    std::string allowed;
    bool opening = false;  // p_inj ≥ sigma_n, which opening_confirmed could allow
};

// The rules, in this order: sigma_n in (0, 0.1 E], |tau| ≤ sigma_n, p_inj 0 in
// a dry scene, p_inj in [0, 10·sigma_n], and p_inj < sigma_n unless the scene
// sets fluid.allow_opening and `opening_confirmed`; every p_inj refusal states
// the one range that applies to the scene. Numbers in the rule text
// are in `unit` (its SI size, e.g. 1 for E or E_pa for Pa) named `unit_name`.
std::optional<LoadRefusal> refuse_loads(const Scene& scene, const Loads& loads, bool opening_confirmed,
                                        double unit, const std::string& unit_name);

// The same as one message in the scene's own units (Pa for a scene written in
// SI), naming the field ("load.p_inj"), its value and what is allowed.
std::optional<std::string> check_loads(const Scene& scene, const Loads& loads);

// std::nullopt unless the world uses the explicit fluid solver and its next
// fluid step n_f·dt exceeds the stability limit of its current state (the
// step would throw); then a message with both values.
std::optional<std::string> check_fluid_step(const World& world);

}  // namespace gouge
