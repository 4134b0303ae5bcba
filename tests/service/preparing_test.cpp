// The command socket while the layer is prepared (CommandServer::
// serve_preparing, on a thread of its own as in the server): commands are
// refused as "preparing" with the state given, and Shutdown is answered and
// asks the preparation to stop.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <zmq.hpp>

#include "service/command_server.h"
#include "peer_socket.h"
#include "service_fixture.h"

namespace gouge::service {
namespace {

TEST(PreparingTest, CommandsAreRefusedAndShutdownStopsThePreparation) {
    zmq::context_t context(1);
    CommandServer commands(context, "tcp://127.0.0.1:0");
    std::atomic<bool> stop_preparing{false}, done{false};
    std::atomic<long> step{0};
    std::thread desk([&] {
        commands.serve_preparing([&] { return "step " + std::to_string(step.load()); },
                                 stop_preparing, done);
    });
    testing::PeerSocket peer(context, commands.endpoint());

    v1::Request info = testing::request(1);
    info.mutable_info();
    step.store(42);
    const v1::Reply refused = peer.call(info);
    EXPECT_FALSE(refused.ok());
    EXPECT_EQ(refused.request_id(), 1u);
    EXPECT_EQ(refused.error().code(), "preparing");
    EXPECT_EQ(refused.error().field(), "info");
    EXPECT_EQ(refused.error().value(), "step 42");
    EXPECT_FALSE(stop_preparing.load());

    v1::Request shutdown = testing::request(2);
    shutdown.mutable_shutdown();
    const v1::Reply stopped = peer.call(shutdown);
    EXPECT_TRUE(stopped.ok());
    EXPECT_EQ(stopped.status().state(), v1::RunStatus::IDLE);
    EXPECT_TRUE(stop_preparing.load());
    done.store(true);
    desk.join();
}

}  // namespace
}  // namespace gouge::service
