#pragma once
// How many connections a socket has, from its monitor events (each
// accepted connection until its disconnect, both named by its file
// descriptor), so that the ZAP handler can refuse a handshake that would
// take the command socket past its limit of peers. Each peer costs a ZeroMQ
// session, its pipes and up to 256 queued replies; without a limit their
// number was bounded only by the file descriptors the process may open.
//
// Counted by descriptor, not by handshake outcomes: a connection can report
// two failures (its ZAP refusal, then "no detail" when its peer hangs up
// mid-handshake) and one disconnect, so handshakes less disconnects leaked
// a place for good each time, and a client retrying a refused handshake
// kept the server full after its peers had left.
#include <cstdint>
#include <mutex>
#include <string>
#include <unordered_set>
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

    // For a connection's handshake: true while the open connections, this
    // one among them, are within the limit. A connection counts from its
    // accept, so one still shaking hands holds its place (a burst cannot pass
    // the limit) and one refused holds it until its peer has closed it.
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
    std::unordered_set<std::int32_t> open_;  // descriptors accepted, not yet disconnected
};

}  // namespace gouge::service
