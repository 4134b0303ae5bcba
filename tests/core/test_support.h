#pragma once
// Small helpers shared by the physics tests.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "core/grains/grains.h"
#include "core/scene/scene.h"

namespace gouge::test {

// The sanitizer build is about 5x slower; long runs are shortened there.
inline bool sanitizer_build() {
    const char* flag = std::getenv("GOUGE_SANITIZER_BUILD");
    return flag != nullptr && std::string(flag) == "1";
}

// Index of the grain with permanent number `id` (rebuilds re-sort grains).
inline int index_of_id(const Grains& g, int id) {
    for (int i = 0; i < g.size(); ++i)
        if (g.id[i] == id) return i;
    return -1;
}

// Prints a measured error next to its tolerance, so a test log shows the margin.
inline void report(const char* what, double error, double tolerance) {
    std::printf("[ measured ] %-48s %.3e (tolerance %.1e)\n", what, error, tolerance);
}

// A small dry layer: 300 interior grains, default contact law unless overridden.
inline Scene small_scene(const std::string& contact_json = "{}", int interior = 300,
                         std::uint64_t seed = 7) {
    return parse_scene(R"({"grains": {"interior": )" + std::to_string(interior) + R"(, "seed": )" +
                       std::to_string(seed) + R"(}, "contact": )" + contact_json + "}");
}

// The fluid forms a test can name, as fluid-section keys: "validated" (the
// default: the compact coupling on 2 d̄ cells with the grains' single-grain
// drag, the form that passes the consolidation test), "central" (the central
// coupling on 2 d̄ wall rows, the form of the wet results documented before
// it), "compact_rows" (the compact coupling on wall rows, no drag) and
// "cells" (the compact coupling on 1 d̄ cells, no drag).
inline nlohmann::json fluid_form(const std::string& name) {
    if (name == "central") return {{"coupling", "central"}};
    if (name == "compact_rows") return {{"coupling", "compact"}, {"grid", "wall_rows"}, {"grain_drag", false}};
    if (name == "cells") return {{"coupling", "compact"}, {"spacing", 1.0}, {"grain_drag", false}};
    return nlohmann::json::object();
}

// The largest k_c (within a factor 1.25, from 1e-9 up) the scene parser
// accepts for `scene` with its fluid section as given: the explicit solver's
// stability limit at the edge of what parsing allows.
inline double largest_accepted_k_c(nlohmann::json scene) {
    double k_c = 1e-9;
    for (;;) {
        scene["fluid"]["k_c"] = 1.25 * k_c;
        try {
            parse_scene(scene.dump());
        } catch (const SceneError&) {
            return k_c;
        }
        k_c *= 1.25;
    }
}

}  // namespace gouge::test
