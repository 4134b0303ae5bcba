// A step the world cannot take ends the run with an error event and leaves
// the server running with its state as it was.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <initializer_list>
#include <vector>

#include "core/preparation/packing.h"
#include "core/fluid/pore_fluid.h"
#include "../core/test_support.h"
#include "service/processor.h"
#include "service_fixture.h"

namespace gouge::service {
namespace {

class EventLog : public Outputs {
  public:
    void event(v1::Event&& e) override { events.push_back(std::move(e)); }
    std::vector<v1::Event> events;
};

// An explicit-solver layer whose state is pushed outside the fluid step's
// stability limit (the recipe of FluidLoads.ExplicitStepAboveTheLimitOfTheStateIsRefused):
// the largest k_c the scene parser accepts, then porosity at its floor and the
// layer compacted by 30 %.
World unstable_explicit_world() {
    nlohmann::json j = {{"grains", {{"interior", 200}, {"aspect", 2.0}, {"seed", 5}}},
                        {"fluid", {{"solver", "explicit"}, {"permeability", "constant"}}}};
    j["fluid"]["k_c"] = test::largest_accepted_k_c(j);
    const Scene scene = parse_scene(j.dump());
    WorldState state = prepare_layer(scene).export_state();
    for (double& phi : state.fluid.porosity) phi = 0.05;
    state.fluid.height *= 0.7;
    return World(scene, state);
}

// The run ended with an error event whose detail holds every one of `words`,
// and the server still answers, with "error" as the last run's reason.
// Returns the step count the server reports.
long expect_error_ending(Processor& p, const EventLog& log, std::initializer_list<const char*> words) {
    bool error_event = false;
    for (const v1::Event& e : log.events)
        if (e.kind() == "error") {
            error_event = true;
            for (const char* w : words) EXPECT_NE(e.detail().find(w), std::string::npos) << e.detail();
        }
    EXPECT_TRUE(error_event);
    v1::Request query = testing::request();
    query.mutable_query();
    const v1::Reply reply = p.handle(query);
    EXPECT_TRUE(reply.ok());
    EXPECT_EQ(reply.query().status().last_reason(), "error");
    return reply.step();
}

TEST(Processor, AStepBeyondTheFluidLimitEndsTheRunNotTheServer) {
    EventLog log;
    Processor p(unstable_explicit_world(), log);
    const std::uint64_t before = p.world().state_hash();
    testing::run_steps(p, 100);  // returns once the run has ended
    EXPECT_EQ(p.world().state_hash(), before);  // refused before anything moved
    expect_error_ending(p, log, {"stability limit"});
}

// A grain flung past the neighbour skin in one step (as an unstable time step
// or an abrupt load would) ends the run at that step with an error event that
// names the knob; the server answers afterwards and its state can be restored.
TEST(Processor, AGrainPastTheSkinInOneStepEndsTheRunNotTheServer) {
    EventLog log;
    World world = testing::small_world();
    const int i = world.grains().n_interior / 3;
    world.mutable_grains().vx[i] = 3.0 * world.scene().integration.skin / world.dt();
    Processor p(std::move(world), log);
    testing::run_steps(p, 100);
    EXPECT_EQ(expect_error_ending(p, log, {"integration.skin", "restore a checkpoint"}), 0)
        << "the refused step is not counted";
}

}  // namespace
}  // namespace gouge::service
