#include "service/peer_count.h"

#include <atomic>
#include <cstdint>
#include <cstring>

namespace gouge::service {

namespace {
std::string monitor_endpoint() {
    static std::atomic<int> next{0};
    return "inproc://gouge-peer-count-" + std::to_string(next.fetch_add(1));
}
}  // namespace

PeerCount::PeerCount(zmq::context_t& context, zmq::socket_t& socket, int limit)
    : events_(context, zmq::socket_type::pair), limit_(limit) {
    const std::string endpoint = monitor_endpoint();
    // Not ZMQ_EVENT_ACCEPTED: sent by the I/O thread between accept and the
    // greeting, it delayed the greeting enough that a client with the wrong
    // mechanism was mostly cut off before it heard ours, and so was never
    // told of the mismatch (24 of 30 CURVE clients of a server without keys).
    if (zmq_socket_monitor(socket.handle(), endpoint.c_str(),
                           ZMQ_EVENT_HANDSHAKE_SUCCEEDED | ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL |
                               ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                               ZMQ_EVENT_HANDSHAKE_FAILED_AUTH | ZMQ_EVENT_DISCONNECTED) != 0)
        throw zmq::error_t();
    events_.set(zmq::sockopt::linger, 0);
    // Connected before the watched socket binds: events are queued from the first.
    events_.connect(endpoint);
}

PeerCount::~PeerCount() { events_.close(); }

// An event is two frames: 2 bytes of event, 4 of value, then the endpoint.
void PeerCount::read_events() {
    for (;;) {
        zmq::message_t head, address;
        if (!events_.recv(head, zmq::recv_flags::dontwait)) return;
        if (head.more()) (void)events_.recv(address, zmq::recv_flags::none);
        if (head.size() < sizeof(std::uint16_t)) continue;
        std::uint16_t event = 0;
        std::memcpy(&event, head.data(), sizeof event);
        // Every connection ends its handshake with one success or one
        // failure, then disconnects: the disconnects of failed ones are not
        // of peers.
        if (event == ZMQ_EVENT_HANDSHAKE_SUCCEEDED) ++open_;
        if (event == ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL ||
            event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL || event == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH)
            ++failed_unclosed_;
        if (event == ZMQ_EVENT_DISCONNECTED) {
            if (failed_unclosed_ > 0)
                --failed_unclosed_;
            else if (open_ > 0)
                --open_;
        }
    }
}

bool PeerCount::admit() {
    std::lock_guard<std::mutex> lock(mutex_);
    read_events();
    return open_ < limit_;
}

void PeerCount::update() {
    std::lock_guard<std::mutex> lock(mutex_);
    read_events();
}

int PeerCount::open() {
    std::lock_guard<std::mutex> lock(mutex_);
    read_events();
    return open_;
}

}  // namespace gouge::service
