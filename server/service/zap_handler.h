#pragma once
// The ZAP handler (ZeroMQ RFC 27): libzmq asks it about every new connection
// on the context's sockets that name a ZAP domain. With a key directory it
// accepts only client keys listed there (without it CURVE would accept any
// key at all); the directory is read again for each handshake, so adding or
// removing a key file takes effect for the next connection (connections
// already made keep their key's role until they close). Without one it
// accepts any client. Either way it refuses, with status 500, a connection
// that would take the command socket past its limit of peers (PeerCount).
#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "service/peer_count.h"

namespace gouge::service {

class ZapHandler {
  public:
    // Binds inproc://zeromq.zap.01 on `context` at once (before any CURVE
    // socket binds, so no handshake goes unchecked) and answers in a thread.
    // `keys_dir` empty: no keys (the NULL mechanism), every client accepted.
    ZapHandler(zmq::context_t& context, std::string keys_dir);
    ~ZapHandler();
    ZapHandler(const ZapHandler&) = delete;
    ZapHandler& operator=(const ZapHandler&) = delete;

    void stop();
    // Counts the connections of `socket` (before it binds) and refuses those
    // past `limit` among its handshakes, which name `domain`.
    void limit_peers(zmq::context_t& context, zmq::socket_t& socket, int limit,
                     const std::string& domain);
    std::uint64_t accepted() const { return accepted_.load(); }
    std::uint64_t refused() const { return refused_.load(); }

  private:
    void loop();
    void answer();
    // "" to accept, else why not (the status code in `status`).
    std::string refusal(const std::vector<zmq::message_t>& frames, std::string& status,
                        std::string& user);

    zmq::socket_t socket_;
    std::string keys_dir_;
    std::atomic<bool> stop_{false};
    std::atomic<std::uint64_t> accepted_{0}, refused_{0};
    std::mutex peers_mutex_;  // limit_peers() comes from another thread
    std::unique_ptr<PeerCount> peers_;
    std::string peers_domain_;
    std::thread thread_;
};

}  // namespace gouge::service
