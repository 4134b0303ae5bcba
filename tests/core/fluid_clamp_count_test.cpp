// The porosity clamp of the permeability law is counted, not hidden: the
// observable clamped_porosity_nodes is the number of fluid-grid nodes whose
// porosity sits at a bound of permeability.h.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/fluid/permeability.h"
#include "core/fluid/pore_fluid.h"
#include "core/observe.h"
#include "core/preparation/packing.h"

namespace gouge {
namespace {

Scene wet_scene() {
    return parse_scene(R"({"grains": {"interior": 200, "aspect": 2.0, "seed": 5}, "fluid": {}})");
}

int count_at_bounds(const FluidState& s) {
    int n = 0;
    for (std::size_t k = 0; k < s.porosity.size(); ++k)
        n += porosity_clamped(s.porosity[k], s.porosity_2d[k]);
    return n;
}

TEST(FluidClampCount, NodesAtTheBoundsAreCounted) {
    const Scene scene = wet_scene();
    WorldState state = prepare_layer(scene).export_state();
    const int nodes = static_cast<int>(state.fluid.porosity.size());
    ASSERT_GT(nodes, 0);

    // A dense prepared layer: whatever the deposit clamped, counted exactly.
    World dense(scene, state);
    EXPECT_EQ(observe(dense).clamped_porosity_nodes, count_at_bounds(dense.pore_fluid()->state()));
    EXPECT_LT(observe(dense).clamped_porosity_nodes, nodes / 2) << "a dense layer is mostly unclamped";

    // Every node forced to the lower bound, as an over-compacted layer would be.
    for (double& phi : state.fluid.porosity) phi = kPhiMin;
    World forced(scene, state);
    EXPECT_EQ(observe(forced).clamped_porosity_nodes, nodes);

    // After a step the deposit is the packing's again, and so is the count.
    forced.step();
    EXPECT_EQ(observe(forced).clamped_porosity_nodes, count_at_bounds(forced.pore_fluid()->state()));
}

}  // namespace
}  // namespace gouge
