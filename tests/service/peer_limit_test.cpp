// The limit of peers on a socket (ZapHandler::limit_peers): past it a
// client's handshake is refused with ZAP status 500, the connections within
// it are served, and a place freed is taken again.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <thread>
#include <zmq.hpp>

#include "service/endpoint.h"
#include "service/zap_handler.h"

namespace gouge::service {
namespace {

// A client with a monitor of its handshake failures.
struct Client {
    Client(zmq::context_t& context, const std::string& endpoint, int number)
        : socket(context, zmq::socket_type::dealer), monitor(context, zmq::socket_type::pair) {
        socket.set(zmq::sockopt::linger, 0);
        const std::string address = "inproc://peer-limit-test-" + std::to_string(number);
        zmq_socket_monitor(socket.handle(), address.c_str(), ZMQ_EVENT_HANDSHAKE_FAILED_AUTH);
        monitor.connect(address);
        socket.connect(endpoint);
    }
    // The ZAP status it was refused with within `wait`, or 0.
    int refused_with(std::chrono::milliseconds wait) {
        zmq::pollitem_t item{monitor.handle(), 0, ZMQ_POLLIN, 0};
        if (zmq::poll(&item, 1, wait) == 0) return 0;
        zmq::message_t head, address;
        (void)monitor.recv(head);
        (void)monitor.recv(address);
        std::uint32_t value = 0;
        std::memcpy(&value, static_cast<const char*>(head.data()) + 2, sizeof value);
        return static_cast<int>(value);
    }
    // Sends and waits for the echo.
    bool served(zmq::socket_t& server) {
        socket.send(zmq::str_buffer("ping"));
        zmq::pollitem_t item{server.handle(), 0, ZMQ_POLLIN, 0};
        if (zmq::poll(&item, 1, std::chrono::seconds(5)) == 0) return false;
        zmq::message_t identity, payload;
        (void)server.recv(identity);
        (void)server.recv(payload);
        return payload.to_string() == "ping";
    }
    ~Client() {
        socket.set(zmq::sockopt::linger, 0);
        zmq_socket_monitor(socket.handle(), nullptr, 0);
    }
    zmq::socket_t socket, monitor;
};

// A ROUTER limited to two peers by a ZAP handler.
struct LimitedServer {
    LimitedServer() : zap(context, ""), socket(context, zmq::socket_type::router) {
        socket.set(zmq::sockopt::linger, 0);
        zap.limit_peers(context, socket, 2, "gouge-commands");
        endpoint = bind_socket(socket, "tcp://127.0.0.1:0");
    }
    ~LimitedServer() {
        socket.close();
        zap.stop();
    }
    // A new client served within about five seconds of retries.
    bool place_taken(int first_number) {
        for (int attempt = first_number; attempt < first_number + 50; ++attempt) {
            Client again(context, endpoint, attempt);
            if (again.refused_with(std::chrono::milliseconds(100)) == 0) return again.served(socket);
        }
        return false;
    }
    zmq::context_t context{1};
    ZapHandler zap;
    zmq::socket_t socket;
    std::string endpoint;
};

TEST(PeerLimitTest, APeerPastTheLimitIsRefusedAndAFreedPlaceIsTaken) {
    LimitedServer server;
    auto first = std::make_unique<Client>(server.context, server.endpoint, 1);
    Client second(server.context, server.endpoint, 2);
    EXPECT_TRUE(first->served(server.socket));
    EXPECT_TRUE(second.served(server.socket));
    {
        Client third(server.context, server.endpoint, 3);
        EXPECT_EQ(third.refused_with(std::chrono::seconds(5)), 500);
    }
    EXPECT_TRUE(second.served(server.socket));
    first.reset();
    EXPECT_TRUE(server.place_taken(4));  // once the server has seen the close
    EXPECT_GE(server.zap.refused(), 1u);
}

// A client refused past the limit that keeps trying, hanging up at every
// moment of its handshake, must not keep the place of a peer that has left.
// (The counting by handshakes less disconnects this replaced passed this
// test but lost places against the Python client's retries:
// tests/python/test_peer_limit.py.)
TEST(PeerLimitTest, RefusedRetriesDoNotKeepAPlaceThatWasFreed) {
    LimitedServer server;
    auto first = std::make_unique<Client>(server.context, server.endpoint, 1);
    Client second(server.context, server.endpoint, 2);
    ASSERT_TRUE(first->served(server.socket));
    ASSERT_TRUE(second.served(server.socket));
    for (int attempt = 0; attempt < 40; ++attempt) {
        // Told, then at once again, hanging up before the answer (what a
        // client that reconnects on refusal and then gives up does).
        Client greedy(server.context, server.endpoint, 100 + 2 * attempt);
        EXPECT_EQ(greedy.refused_with(std::chrono::seconds(5)), 500);
        Client hasty(server.context, server.endpoint, 101 + 2 * attempt);
        std::this_thread::sleep_for(std::chrono::microseconds(50 * (attempt % 20)));
    }
    first.reset();
    EXPECT_TRUE(server.place_taken(200)) << "a freed place was never taken again";
}

}  // namespace
}  // namespace gouge::service
