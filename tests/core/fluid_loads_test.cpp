// Runtime refusal of loads and of an unstable explicit fluid state
// (core/load_check.h), as the service applies them between steps.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/load_check.h"
#include "core/preparation/packing.h"
#include "core/fluid/pore_fluid.h"
#include "test_support.h"

namespace gouge {
namespace {

nlohmann::json wet_scene(bool allow_opening) {
    return {{"grains", {{"interior", 300}, {"seed", 3}}},
            {"load", {{"sigma_n", 1e-3}, {"tau_over_sigma_n", 0.2}}},
            {"fluid", {{"allow_opening", allow_opening}}}};
}

void expect_refused(const std::optional<std::string>& r, const char* field) {
    ASSERT_TRUE(r.has_value()) << field << " accepted";
    EXPECT_NE(r->find(field), std::string::npos) << *r;
    EXPECT_NE(r->find("allowed"), std::string::npos) << *r;
}

TEST(FluidLoads, PressureAtOrAboveSigmaNIsRefusedUnlessOpeningIsAllowed) {
    const Scene closed = parse_scene(wet_scene(false).dump());
    const Scene open = parse_scene(wet_scene(true).dump());
    EXPECT_FALSE(check_loads(closed, Loads{1e-3, 0.2e-3, 0.5e-3}));
    expect_refused(check_loads(closed, Loads{1e-3, 0.2e-3, 1e-3}), "load.p_inj");
    const auto r = check_loads(closed, Loads{1e-3, 0.2e-3, 1.5e-3});
    expect_refused(r, "load.p_inj");
    EXPECT_NE(r->find("allow_opening"), std::string::npos) << *r;
    EXPECT_NE(r->find("0.0015"), std::string::npos) << *r;  // the value
    EXPECT_FALSE(check_loads(open, Loads{1e-3, 0.2e-3, 1.5e-3}));
    expect_refused(check_loads(open, Loads{1e-3, 0.2e-3, 11e-3}), "load.p_inj");  // > 10·sigma_n
    expect_refused(check_loads(open, Loads{1e-3, 0.2e-3, -1e-4}), "load.p_inj");
    expect_refused(check_loads(open, Loads{1e-3, 0.2e-3, NAN}), "load.p_inj");
}

TEST(FluidLoads, StressesAndDryScenesAreChecked) {
    const Scene wet = parse_scene(wet_scene(false).dump());
    expect_refused(check_loads(wet, Loads{0.0, 0.0, 0.0}), "load.sigma_n");
    expect_refused(check_loads(wet, Loads{0.2, 0.0, 0.0}), "load.sigma_n");
    expect_refused(check_loads(wet, Loads{1e-3, 1.1e-3, 0.0}), "load.tau");
    nlohmann::json dry = wet_scene(false);
    dry.erase("fluid");
    const Scene d = parse_scene(dry.dump());
    EXPECT_FALSE(check_loads(d, Loads{1e-3, 0.2e-3, 0.0}));
    expect_refused(check_loads(d, Loads{1e-3, 0.2e-3, 1e-4}), "load.p_inj");
}

// An explicit scene is accepted for its worst case over the porosity clamp
// range with a 10% compaction margin; a state outside that (here restored at
// the smallest porosity and 30% compaction) is caught before the step throws.
TEST(FluidLoads, ExplicitStepAboveTheLimitOfTheStateIsRefused) {
    nlohmann::json j = wet_scene(false);
    j["fluid"] = {{"solver", "explicit"}, {"permeability", "constant"}};
    j["fluid"]["k_c"] = test::largest_accepted_k_c(j);
    const Scene scene = parse_scene(j.dump());
    World world = prepare_layer(scene);
    EXPECT_FALSE(check_fluid_step(world));
    world.run(10);
    EXPECT_FALSE(check_fluid_step(world));

    WorldState state = world.export_state();
    for (double& phi : state.fluid.porosity) phi = 0.05;
    state.fluid.height *= 0.7;
    World squeezed(scene, state);
    const auto r = check_fluid_step(squeezed);
    ASSERT_TRUE(r.has_value());
    EXPECT_NE(r->find("stability limit"), std::string::npos) << *r;
    EXPECT_LT(squeezed.pore_fluid()->explicit_limit(), scene.fluid->n_f * squeezed.dt());
}

}  // namespace
}  // namespace gouge
