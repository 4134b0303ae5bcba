#pragma once
// Small helpers shared by the physics tests.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/grains.h"
#include "core/scene.h"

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

}  // namespace gouge::test
