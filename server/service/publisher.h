#pragma once
// The diagnostics publisher: frames and events go through a bounded queue to
// a thread that owns the PUB socket. A slow or absent subscriber never slows
// the simulation: a full queue drops (counted), and the socket never blocks.
#include <atomic>
#include <string>
#include <thread>
#include <zmq.hpp>

#include "gouge.pb.h"
#include "service/bounded_queue.h"
#include "service/curve_keys.h"

namespace gouge::service {

class Publisher {
  public:
    // Binds `endpoint` (a tcp port 0 picks a free one; see endpoint()).
    // `curve`: the server's key pair (subscribers need a listed key), or null.
    Publisher(zmq::context_t& context, const std::string& endpoint,
              const KeyPair* curve = nullptr);
    ~Publisher();
    Publisher(const Publisher&) = delete;
    Publisher& operator=(const Publisher&) = delete;

    const std::string& endpoint() const { return endpoint_; }
    void publish(v1::Frame&& frame);
    void publish(v1::Event&& event);
    std::uint64_t dropped() const { return queue_.dropped(); }
    void stop();  // sends what is queued, then closes the socket

  private:
    struct Message {
        bool is_event = false;
        v1::Frame frame;
        v1::Event event;
    };
    void loop();

    zmq::socket_t socket_;
    std::string endpoint_;
    BoundedQueue<Message> queue_;
    std::uint64_t seq_ = 0;
    std::thread thread_;
};

}  // namespace gouge::service
