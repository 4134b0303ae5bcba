// Queries answered by the I/O thread from the simulation thread's views
// (service/query_board.h), through the real sockets and threads: every reply
// is of one step boundary, after its Query and every command sent before it,
// and a flood of them changes nothing in the physics.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <zmq.hpp>

#include "service/command_server.h"
#include "service/simulation_thread.h"
#include "peer_socket.h"
#include "service_fixture.h"

namespace gouge::service {
namespace {

using testing::PeerSocket;
using testing::request;
using testing::small_world;

// A server's threads on a loopback port: the command socket, the simulation.
class LiveServer {
  public:
    LiveServer()
        : processor_(small_world(), outputs_),
          commands_(context_, "tcp://127.0.0.1:0"),
          simulation_(processor_, context_, commands_.reply_endpoint()),
          serving_([this] { commands_.serve(simulation_, stop_); }) {}
    ~LiveServer() {
        stop_.store(true);
        serving_.join();
        simulation_.stop();
    }
    zmq::context_t& context() { return context_; }
    const std::string& endpoint() const { return commands_.endpoint(); }

  private:
    zmq::context_t context_{1};
    Outputs outputs_;
    Processor processor_;
    CommandServer commands_;
    SimulationThread simulation_;
    std::atomic<bool> stop_{false};
    std::thread serving_;
};

v1::Request query_request(std::uint64_t id, int bins = 0, bool pressure = false) {
    v1::Request r = request(id);
    r.mutable_query()->set_profile_bins(bins);
    r.mutable_query()->set_pressure(pressure);
    return r;
}

v1::Request run_request(std::uint64_t id, long steps) {
    v1::Request r = request(id);
    r.mutable_run()->set_steps(steps);
    return r;
}

// All of a reply's fields from one step boundary.
void expect_consistent(const v1::Reply& reply, long run_start) {
    ASSERT_TRUE(reply.ok()) << reply.error().message();
    const v1::QueryReply& q = reply.query();
    EXPECT_EQ(q.observables().step(), reply.step());
    EXPECT_EQ(q.observables().time(), reply.time());
    if (q.status().state() == v1::RunStatus::RUNNING) {
        EXPECT_EQ(q.status().steps_done(), reply.step() - run_start);
        EXPECT_EQ(q.state_hash(), 0u);
    } else {
        EXPECT_NE(q.state_hash(), 0u);
    }
}

// The hash of the small layer after `steps` steps, without any threads.
std::uint64_t quiet_hash(long steps) {
    Outputs outputs;
    Processor twin(small_world(), outputs);
    testing::run_steps(twin, steps);
    return twin.world().state_hash();
}

// One peer keeping 64 Queries in flight while another runs and waits.
TEST(QueryViewTest, AFloodIsAnsweredConsistentlyAndLeavesTheStateAlone) {
    constexpr long kSteps = 3000;
    LiveServer server;
    std::atomic<bool> flooding{true};
    std::atomic<long> answered{0}, inconsistent{0};
    std::thread flood([&] {
        PeerSocket peer(server.context(), server.endpoint());
        std::uint64_t id = 0;
        for (int k = 0; k < 64; ++k) peer.send(query_request(++id));
        while (flooding.load()) {
            const v1::Reply reply = peer.receive();
            const v1::QueryReply& q = reply.query();
            if (!reply.ok() || q.observables().step() != reply.step() ||
                (q.status().state() == v1::RunStatus::RUNNING &&
                 q.status().steps_done() != reply.step()))
                inconsistent.fetch_add(1);
            answered.fetch_add(1);
            peer.send(query_request(++id));
        }
    });
    PeerSocket client(server.context(), server.endpoint());
    const v1::Reply started = client.call(run_request(1, kSteps));
    ASSERT_TRUE(started.ok());
    v1::Reply last;
    for (std::uint64_t id = 2;; ++id) {
        last = client.call(query_request(id));
        expect_consistent(last, 0);
        if (last.query().status().last_finished() >= started.run().run_id()) break;
    }
    flooding.store(false);
    flood.join();
    EXPECT_GT(answered.load(), 64);
    EXPECT_EQ(inconsistent.load(), 0);
    // The reply that says the run finished shows the state it finished in.
    EXPECT_EQ(last.query().status().state(), v1::RunStatus::IDLE);
    EXPECT_EQ(last.step(), kSteps);
    EXPECT_EQ(last.query().state_hash(), quiet_hash(kSteps));
}

// Sent back to back without waiting: the Query sees the Run before it.
TEST(QueryViewTest, AQueryReflectsTheCommandsSentBeforeIt) {
    LiveServer server;
    PeerSocket client(server.context(), server.endpoint());
    client.send(run_request(1, 1000000));
    client.send(query_request(2));
    const v1::Reply run = client.receive();
    const v1::Reply query = client.receive();
    ASSERT_TRUE(run.ok());
    ASSERT_EQ(query.request_id(), 2u);
    expect_consistent(query, 0);
    EXPECT_EQ(query.query().status().state(), v1::RunStatus::RUNNING);
    EXPECT_EQ(query.query().status().run_id(), run.run().run_id());
    v1::Request stop = request(3);
    stop.mutable_stop();
    client.send(stop);
    client.send(query_request(4));
    (void)client.receive();
    const v1::Reply stopped = client.receive();
    EXPECT_EQ(stopped.query().status().state(), v1::RunStatus::IDLE);
    EXPECT_EQ(stopped.query().status().last_reason(), "stopped");
    EXPECT_EQ(stopped.query().state_hash(), quiet_hash(stopped.step()));
}

// Queries that ask for profiles (of different sizes) while a run steps, each
// answered with what it asked for, from the same step as the rest.
TEST(QueryViewTest, ProfilesAreAnsweredAsAsked) {
    LiveServer server;
    PeerSocket client(server.context(), server.endpoint());
    client.call(run_request(1, 1000000));
    for (int bins : {5, 8, 5, 0}) client.send(query_request(100 + bins, bins));
    for (int k = 0; k < 4; ++k) {
        const v1::Reply reply = client.receive();
        expect_consistent(reply, 0);
        const int bins = static_cast<int>(reply.request_id()) - 100;
        EXPECT_EQ(reply.query().profiles().z_size(), bins) << "bins " << bins;
    }
    const v1::Reply refused = client.call(query_request(7, -1));
    EXPECT_FALSE(refused.ok());
    EXPECT_EQ(refused.error().field(), "query.profile_bins");
}

}  // namespace
}  // namespace gouge::service
