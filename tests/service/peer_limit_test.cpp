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

TEST(PeerLimitTest, APeerPastTheLimitIsRefusedAndAFreedPlaceIsTaken) {
    zmq::context_t context(1);
    ZapHandler zap(context, "");
    zmq::socket_t server(context, zmq::socket_type::router);
    server.set(zmq::sockopt::linger, 0);
    zap.limit_peers(context, server, 2, "gouge-commands");
    const std::string endpoint = bind_socket(server, "tcp://127.0.0.1:0");
    {
        auto first = std::make_unique<Client>(context, endpoint, 1);
        Client second(context, endpoint, 2);
        EXPECT_TRUE(first->served(server));
        EXPECT_TRUE(second.served(server));
        {
            Client third(context, endpoint, 3);
            EXPECT_EQ(third.refused_with(std::chrono::seconds(5)), 500);
        }
        EXPECT_TRUE(second.served(server));
        first.reset();
        // The place is free once the server has seen the close.
        bool taken = false;
        for (int attempt = 4; attempt < 54 && !taken; ++attempt) {
            Client again(context, endpoint, attempt);
            if (again.refused_with(std::chrono::milliseconds(100)) == 0) taken = again.served(server);
        }
        EXPECT_TRUE(taken);
    }
    EXPECT_GE(zap.refused(), 1u);
    server.close();
    zap.stop();
}

}  // namespace
}  // namespace gouge::service
