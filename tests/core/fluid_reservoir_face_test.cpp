// No flow, no change (SPEC §4): with k → 0 a step of P_inj must leave the
// layer's pore pressure alone beyond the grains at the injection face, since
// no fluid can reach it and the total stress does not change. On wall rows
// the held bottom row owns the layer's lowest half cell, whose pressure
// jumps with P_inj with no flow at all and pushes the grains within 1.5 cells
// of the face; the skeleton's answer then pressurises rows deep inside. On a
// cell grid the reservoir meets the layer only at the wall face, so the step
// enters by flow or not at all (docs/fluid.md, "Where the reservoir meets the
// layer").
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/fluid/pore_fluid.h"
#include "core/preparation/packing.h"
#include "test_support.h"

namespace gouge {
namespace {

// A 300-grain layer prepared at rest (tau = 0) with no flow to speak of;
// `grains` adds grains keys (the lattice layout).
nlohmann::json sealed_layer_at_rest(const nlohmann::json& fluid, const nlohmann::json& grains) {
    nlohmann::json f = fluid;
    f["k_c"] = 1e-20;
    nlohmann::json g = {{"interior", 300}, {"aspect", 1.0}, {"seed", 1}};
    g.update(grains);
    return {{"name", "no-flow-step"}, {"grains", g}, {"fluid", f}, {"load", {{"tau_over_sigma_n", 0.0}}}};
}

// The row means of the pressure after `ramp` + `after` t0 in which P_inj
// rises by `step` over the ramp (quasi-static, no elastic impulse).
std::vector<double> rows_after(const nlohmann::json& fluid, const nlohmann::json& grains, double step, double ramp,
                               double after, std::vector<double>* z = nullptr) {
    World world = prepare_layer(parse_scene(sealed_layer_at_rest(fluid, grains).dump()));
    world.run(static_cast<long>(200.0 / world.dt()));
    Loads loads = world.loads();
    const double p0 = loads.p_inj;
    const long ramp_steps = static_cast<long>(ramp / world.dt());
    constexpr long kRampStride = 20;  // P_inj rises every kRampStride steps
    for (long s = 0; s < ramp_steps; s += kRampStride) {
        loads.p_inj = p0 + step * static_cast<double>(s + kRampStride) / ramp_steps;
        world.set_loads(loads);
        world.run(kRampStride);
    }
    loads.p_inj = p0 + step;
    world.set_loads(loads);
    world.run(static_cast<long>(after / world.dt()));
    const FluidReadings o = observe_fluid(*world.pore_fluid());
    if (z) *z = o.row_z;
    return o.row_pressure;
}

// The largest change of a row's mean pressure more than `beyond` d̄ above the
// injection face that a step of 0.05 σ_n makes, in fractions of the step:
// against the same layer with no step (the same steps, bit for bit), so that
// what the packing does on its own at rest is not counted.
double largest_row_change_beyond(const nlohmann::json& fluid, double beyond, double ramp, double after,
                                 const nlohmann::json& grains = nlohmann::json::object()) {
    const double step = 0.05 * Loads{}.sigma_n;
    std::vector<double> z;
    const std::vector<double> stepped = rows_after(fluid, grains, step, ramp, after, &z);
    const std::vector<double> unstepped = rows_after(fluid, grains, 0.0, ramp, after);
    double largest = 0.0;
    for (std::size_t j = 0; j < z.size(); ++j)
        if (z[j] > beyond) largest = std::max(largest, std::abs(stepped[j] - unstepped[j]) / step);
    return largest;
}

TEST(FluidReservoirFace, NoFlowStepStaysAtTheFaceOnCells) {
    const double ramp = test::sanitizer_build() ? 300.0 : 1000.0;
    // Tolerance: the 2 % of the step the acceptance allows beyond 2 d̄. With
    // k_c = 1e-20 the flow in the watch is ~1e-14 of the step, so what is
    // measured is the coupling alone.
    const double cells = largest_row_change_beyond(test::fluid_form("cells"), 2.0, ramp, 500.0);
    test::report("no-flow step, compact on 1 d̄ cells (beyond 2 d̄)", cells, 0.02);
    EXPECT_LT(cells, 0.02);
    // The validated form (compact on 2 d̄ cells, with the grains' drag)
    // passes it too: no pressure enters without flow.
    const double coarse = largest_row_change_beyond(test::fluid_form("validated"), 2.0, ramp, 500.0);
    test::report("no-flow step, the validated form (beyond 2 d̄)", coarse, 0.02);
    EXPECT_LT(coarse, 0.02);
}

// And on an elastic crystal (equal discs in hexagonal rows, no rattlers):
// the validated form at 2 d̄ and at 1 d̄.
TEST(FluidReservoirFace, NoFlowStepStaysAtTheFaceOnALattice) {
    const double ramp = test::sanitizer_build() ? 300.0 : 1000.0;
    const nlohmann::json lattice = {{"layout", "lattice"}};
    nlohmann::json fine = test::fluid_form("validated");
    fine["spacing"] = 1.0;
    for (const auto& fluid : {test::fluid_form("validated"), fine}) {
        const double change = largest_row_change_beyond(fluid, 2.0, ramp, 500.0, lattice);
        test::report(("no-flow step on a lattice, " + fluid.dump() + " (beyond 2 d̄)").c_str(), change, 0.02);
        EXPECT_LT(change, 0.02);
    }
}

// What the cell grid removed, kept as a measurement of the old layout: on
// 2 d̄ wall rows the same step carries a large part of itself deep into a
// layer no fluid reaches (half of it and more on 600-grain packings).
TEST(FluidReservoirFace, NoFlowStepReachesTheLayerOnWallRows) {
    const double ramp = test::sanitizer_build() ? 300.0 : 1000.0;
    const double rows = largest_row_change_beyond(test::fluid_form("compact_rows"), 2.0, ramp, 500.0);
    test::report("no-flow step, compact on 2 d̄ wall rows (beyond 2 d̄)", rows, 0.1);
    EXPECT_GT(rows, 0.1);
}

}  // namespace
}  // namespace gouge
