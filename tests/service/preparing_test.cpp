// The command socket while the layer is prepared (CommandServer::
// serve_preparing, on a thread of its own as in the server): commands are
// refused as "preparing" with the state given, and Shutdown is answered and
// asks the preparation to stop.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <zmq.hpp>

#include "service/command_server.h"
#include "service_fixture.h"

namespace gouge::service {
namespace {

v1::Reply call(zmq::socket_t& peer, const v1::Request& r) {
    peer.send(zmq::message_t(), zmq::send_flags::sndmore);
    peer.send(zmq::buffer(r.SerializeAsString()), zmq::send_flags::none);
    zmq::pollitem_t item{peer.handle(), 0, ZMQ_POLLIN, 0};
    v1::Reply reply;
    if (zmq::poll(&item, 1, std::chrono::seconds(10)) == 0) {
        ADD_FAILURE() << "no reply within 10 s";
        return reply;
    }
    zmq::message_t part;
    do {
        (void)peer.recv(part, zmq::recv_flags::none);
    } while (part.more());
    reply.ParseFromArray(part.data(), static_cast<int>(part.size()));
    return reply;
}

TEST(PreparingTest, CommandsAreRefusedAndShutdownStopsThePreparation) {
    zmq::context_t context(1);
    CommandServer commands(context, "tcp://127.0.0.1:0");
    std::atomic<bool> stop_preparing{false}, done{false};
    std::atomic<long> step{0};
    std::thread desk([&] {
        commands.serve_preparing([&] { return "step " + std::to_string(step.load()); },
                                 stop_preparing, done);
    });
    zmq::socket_t peer(context, zmq::socket_type::dealer);
    peer.set(zmq::sockopt::linger, 0);
    peer.connect(commands.endpoint());

    v1::Request info = testing::request(1);
    info.mutable_info();
    step.store(42);
    const v1::Reply refused = call(peer, info);
    EXPECT_FALSE(refused.ok());
    EXPECT_EQ(refused.request_id(), 1u);
    EXPECT_EQ(refused.error().code(), "preparing");
    EXPECT_EQ(refused.error().field(), "info");
    EXPECT_EQ(refused.error().value(), "step 42");
    EXPECT_FALSE(stop_preparing.load());

    v1::Request shutdown = testing::request(2);
    shutdown.mutable_shutdown();
    const v1::Reply stopped = call(peer, shutdown);
    EXPECT_TRUE(stopped.ok());
    EXPECT_EQ(stopped.status().state(), v1::RunStatus::IDLE);
    EXPECT_TRUE(stop_preparing.load());
    done.store(true);
    desk.join();
}

}  // namespace
}  // namespace gouge::service
