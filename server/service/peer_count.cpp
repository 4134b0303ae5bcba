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
    if (zmq_socket_monitor(socket.handle(), endpoint.c_str(),
                           ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED) != 0)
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
        std::int32_t descriptor = 0;
        std::memcpy(&event, head.data(), sizeof event);
        if (head.size() >= sizeof event + sizeof descriptor)
            std::memcpy(&descriptor, static_cast<const char*>(head.data()) + sizeof event,
                        sizeof descriptor);
        // A descriptor is reused only after its close, whose event comes first.
        if (event == ZMQ_EVENT_ACCEPTED) open_.insert(descriptor);
        if (event == ZMQ_EVENT_DISCONNECTED) open_.erase(descriptor);
    }
}

bool PeerCount::admit() {
    std::lock_guard<std::mutex> lock(mutex_);
    read_events();
    return static_cast<int>(open_.size()) <= limit_;
}

void PeerCount::update() {
    std::lock_guard<std::mutex> lock(mutex_);
    read_events();
}

int PeerCount::open() {
    std::lock_guard<std::mutex> lock(mutex_);
    read_events();
    return static_cast<int>(open_.size());
}

}  // namespace gouge::service
