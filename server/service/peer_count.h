#pragma once
// How many peers a socket has, from its monitor events (handshakes that
// succeeded less their disconnects), so that the ZAP handler can refuse a
// handshake that would take the command socket past its limit of peers. Each peer costs a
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

    // For a connection's handshake: true while the peers are fewer than the
    // limit. A peer counts once its handshake has succeeded, so handshakes
    // that are answered at the same moment may each be let in: a burst of
    // connections can pass the limit by those still shaking hands.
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
    int failed_unclosed_ = 0;  // handshakes that failed, their disconnects to come
};

}  // namespace gouge::service
