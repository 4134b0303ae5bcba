#pragma once
// How many connections a socket has open, from its monitor events (accepted
// less disconnected), so that the ZAP handler can refuse a handshake that
// would take the command socket past its limit of peers. Each peer costs a
// ZeroMQ session, its pipes and up to 256 queued replies; without a limit
// their number was bounded only by the file descriptors the process may open.
#include <mutex>
#include <string>
#include <zmq.hpp>

namespace gouge::service {

class PeerCount {
  public:
    // Watches `socket`, which must not have bound yet (so that no
    // connection goes uncounted). `limit`: the connections allowed at once.
    PeerCount(zmq::context_t& context, zmq::socket_t& socket, int limit);
    ~PeerCount();
    PeerCount(const PeerCount&) = delete;
    PeerCount& operator=(const PeerCount&) = delete;

    // For the handshake of a connection just accepted (and so counted):
    // true while the connections open, that one among them, are within the
    // limit. A connection refused is counted until it closes, which the
    // refusal makes it do at once.
    bool admit();
    int open();
    int limit() const { return limit_; }
    // The monitor's socket, for a poll that reads its events as they come
    // (update()), so that they never fill its queue.
    void* events_handle() { return events_.handle(); }
    void update();

  private:
    void read_events();  // under mutex_

    std::mutex mutex_;
    zmq::socket_t events_;
    const int limit_;
    int open_ = 0;
};

}  // namespace gouge::service
