#pragma once
// A client's DEALER socket for the tests that talk to the service's real
// sockets: requests out, replies in, with a 10 s limit on each wait.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <zmq.hpp>

#include "gouge.pb.h"

namespace gouge::service::testing {

class PeerSocket {
  public:
    PeerSocket(zmq::context_t& context, const std::string& endpoint)
        : socket_(context, zmq::socket_type::dealer) {
        socket_.set(zmq::sockopt::linger, 0);
        socket_.connect(endpoint);
    }
    void send(const v1::Request& r) {
        socket_.send(zmq::message_t(), zmq::send_flags::sndmore);  // as REQ would
        socket_.send(zmq::buffer(r.SerializeAsString()), zmq::send_flags::none);
    }
    // The next reply (fails the test after 10 s without one).
    v1::Reply receive() {
        zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
        v1::Reply reply;
        if (zmq::poll(&item, 1, std::chrono::seconds(10)) == 0) {
            ADD_FAILURE() << "no reply within 10 s";
            return reply;
        }
        zmq::message_t part;
        do {
            (void)socket_.recv(part, zmq::recv_flags::none);
        } while (part.more());
        reply.ParseFromArray(part.data(), static_cast<int>(part.size()));
        return reply;
    }
    v1::Reply call(const v1::Request& r) {
        send(r);
        return receive();
    }

  private:
    zmq::socket_t socket_;
};

}  // namespace gouge::service::testing
