// fluid.tolerance: the matrix-free implicit solves stop at that fraction of
// the step's increment. Looser costs fewer sweeps and moves the pressure by
// no more than the tolerance allows; out of range is refused by name.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/fluid/pore_fluid.h"
#include "core/observe.h"
#include "core/preparation/packing.h"
#include "test_support.h"

namespace gouge {
namespace {

Scene wet(const std::string& tolerance) {
    return parse_scene(R"({"grains": {"interior": 200, "aspect": 2.0, "seed": 5},
        "load": {"sigma_n": 1e-3, "tau": 2e-4, "p_inj": 2e-4}, "fluid": {"k_c": 3e-6)" +
                       tolerance + "}}");
}

struct Outcome {
    long sweeps;
    double top_pressure;
};

Outcome run(const Scene& scene, const WorldState& start) {
    World w(scene, start);
    Loads loads = w.loads();
    loads.p_inj = 3e-4;  // a step for the fluid to diffuse
    w.set_loads(loads);
    w.run(300);
    return {w.pore_fluid()->solver().sweeps(), observe(w).top_pressure};
}

TEST(FluidTolerance, LooserCostsFewerSweepsAndMovesThePressureLittle) {
    const Scene tight = wet(""), loose = wet(R"(, "tolerance": 1e-2)");
    EXPECT_EQ(tight.fluid->tolerance, 1e-5);
    const WorldState start = prepare_layer(tight).export_state();
    const Outcome a = run(tight, start), b = run(loose, start);
    EXPECT_LT(b.sweeps, a.sweeps) << "1e-2 must stop earlier than 1e-5";
    // Each step's error is at most 1e-2 of its increment, and the increments of
    // 300 steps sum to less than the 1e-4 E step: 1e-6 E bounds the difference.
    test::report("top pressure, tolerance 1e-2 against 1e-5 [E]", std::abs(a.top_pressure - b.top_pressure),
                 1e-6);
    EXPECT_LT(std::abs(a.top_pressure - b.top_pressure), 1e-6);
}

TEST(FluidTolerance, OutOfRangeIsRefusedByName) {
    for (const char* bad : {R"(, "tolerance": 0.5)", R"(, "tolerance": 0)"}) {
        try {
            wet(bad);
            FAIL() << bad;
        } catch (const SceneError& e) {
            EXPECT_EQ(e.key(), "fluid.tolerance");
        }
    }
}

}  // namespace
}  // namespace gouge
