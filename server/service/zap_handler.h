#pragma once
// The ZAP handler (ZeroMQ RFC 27) of a CURVE-protected server: libzmq asks it
// about every new connection on the context's CURVE sockets, and it accepts
// only client keys listed in the key directory. Without it CURVE would
// accept any key at all. The directory is read again for each handshake, so
// adding or removing a key file takes effect for the next connection
// (connections already made keep their key's role until they close).
#include <atomic>
#include <string>
#include <thread>
#include <zmq.hpp>

namespace gouge::service {

class ZapHandler {
  public:
    // Binds inproc://zeromq.zap.01 on `context` at once (before any CURVE
    // socket binds, so no handshake goes unchecked) and answers in a thread.
    ZapHandler(zmq::context_t& context, std::string keys_dir);
    ~ZapHandler();
    ZapHandler(const ZapHandler&) = delete;
    ZapHandler& operator=(const ZapHandler&) = delete;

    void stop();
    std::uint64_t accepted() const { return accepted_.load(); }
    std::uint64_t refused() const { return refused_.load(); }

  private:
    void loop();
    void answer();

    zmq::socket_t socket_;
    std::string keys_dir_;
    std::atomic<bool> stop_{false};
    std::atomic<std::uint64_t> accepted_{0}, refused_{0};
    std::thread thread_;
};

}  // namespace gouge::service
