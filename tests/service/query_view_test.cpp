// Queries answered by the I/O thread from the simulation thread's views
// (service/query_board.h), through the real sockets and threads: every reply
// is of one step boundary, after its Query and every command sent before it,
// and a flood of them changes nothing in the physics.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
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

// A Query to be answered once run `run_id` has ended, or after `wait_ms`.
v1::Request after_run_request(std::uint64_t id, std::uint64_t run_id, std::uint32_t wait_ms) {
    v1::Request r = request(id);
    r.mutable_query()->set_after_run(run_id);
    r.mutable_query()->set_wait_ms(wait_ms);
    return r;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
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


// query.after_run: the reply comes when the run has ended, once, with the
// state it ended in; nobody polls.
TEST(QueryViewTest, AQueryAfterARunIsAnsweredAtItsEnd) {
    constexpr long kSteps = 3000;
    LiveServer server;
    PeerSocket client(server.context(), server.endpoint());
    PeerSocket other(server.context(), server.endpoint());
    const v1::Reply started = client.call(run_request(1, kSteps));
    ASSERT_TRUE(started.ok());
    client.send(after_run_request(2, started.run().run_id(), 10000));
    // Another peer's plain Query is not held behind the waiting one.
    const v1::Reply plain = other.call(query_request(3));
    ASSERT_TRUE(plain.ok());
    const v1::Reply ended = client.receive();
    ASSERT_TRUE(ended.ok()) << ended.error().message();
    EXPECT_EQ(ended.request_id(), 2u);
    EXPECT_GE(ended.query().status().last_finished(), started.run().run_id());
    EXPECT_EQ(ended.query().status().state(), v1::RunStatus::IDLE);
    EXPECT_EQ(ended.step(), kSteps);
    EXPECT_EQ(ended.query().state_hash(), quiet_hash(kSteps));
    // A run that has ended already: answered at once.
    const auto start = std::chrono::steady_clock::now();
    const v1::Reply again = client.call(after_run_request(4, started.run().run_id(), 10000));
    EXPECT_LT(seconds_since(start), 1.0);
    EXPECT_EQ(again.step(), kSteps);
}

// Several peers waiting for the same run are all told at its end.
TEST(QueryViewTest, EveryoneWaitingForARunIsTold) {
    LiveServer server;
    PeerSocket client(server.context(), server.endpoint());
    const v1::Reply started = client.call(run_request(1, 2000));
    std::vector<std::unique_ptr<PeerSocket>> waiting;
    for (int k = 0; k < 3; ++k) {
        waiting.push_back(std::make_unique<PeerSocket>(server.context(), server.endpoint()));
        waiting.back()->send(after_run_request(10 + k, started.run().run_id(), 10000));
    }
    for (auto& peer : waiting) {
        const v1::Reply r = peer->receive();
        EXPECT_EQ(r.query().status().last_finished(), started.run().run_id());
        EXPECT_EQ(r.step(), 2000);
    }
}

// A run that does not end within wait_ms (too long, or paused): the Query is
// answered as the run stands after wait_ms, not before, and the run goes on.
TEST(QueryViewTest, AWaitForARunsEndRunsOutAfterWaitMs) {
    LiveServer server;
    PeerSocket client(server.context(), server.endpoint());
    const v1::Reply started = client.call(run_request(1, 100000000));
    auto start = std::chrono::steady_clock::now();
    const v1::Reply running = client.call(after_run_request(2, started.run().run_id(), 150));
    const double waited = seconds_since(start);
    EXPECT_GE(waited, 0.15);
    EXPECT_LT(waited, 5.0);
    EXPECT_EQ(running.query().status().state(), v1::RunStatus::RUNNING);
    EXPECT_LT(running.query().status().last_finished(), started.run().run_id());
    v1::Request pause = request(3);
    pause.mutable_pause();
    ASSERT_TRUE(client.call(pause).ok());
    start = std::chrono::steady_clock::now();
    const v1::Reply paused = client.call(after_run_request(4, started.run().run_id(), 150));
    EXPECT_GE(seconds_since(start), 0.15) << "a paused run has not ended";
    EXPECT_EQ(paused.query().status().state(), v1::RunStatus::PAUSED);
    v1::Request stop = request(5);
    stop.mutable_stop();
    client.send(stop);
    client.send(after_run_request(6, started.run().run_id(), 10000));
    (void)client.receive();
    const v1::Reply stopped = client.receive();
    EXPECT_EQ(stopped.query().status().last_reason(), "stopped");
}

TEST(QueryViewTest, AWaitOutsideItsBoundsIsRefusedNamingTheField) {
    LiveServer server;
    PeerSocket client(server.context(), server.endpoint());
    for (auto [after_run, wait_ms] : {std::pair<std::uint64_t, std::uint32_t>{1, 0}, {1, 60001}, {0, 100}}) {
        const v1::Reply r = client.call(after_run_request(7, after_run, wait_ms));
        EXPECT_FALSE(r.ok()) << after_run << " " << wait_ms;
        EXPECT_EQ(r.error().field(), "query.wait_ms");
        EXPECT_EQ(r.error().value(), std::to_string(wait_ms));
    }
    const v1::Reply started = client.call(run_request(8, 10));
    EXPECT_TRUE(client.call(after_run_request(9, started.run().run_id(), 60000)).ok())
        << "the bound itself is allowed";
}

}  // namespace
}  // namespace gouge::service
