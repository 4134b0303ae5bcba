#include "service/publisher.h"

#include "service/endpoint.h"

namespace gouge::service {

namespace {
constexpr std::size_t kQueueCapacity = 4096;  // ~ seconds of frames at any sane cadence
constexpr int kSendHighWaterMark = 10000;     // per subscriber, inside ZeroMQ
}  // namespace

Publisher::Publisher(zmq::context_t& context, const std::string& endpoint, const KeyPair* curve)
    : socket_(context, zmq::socket_type::pub), queue_(kQueueCapacity) {
    if (curve) make_curve_server(socket_, *curve);
    socket_.set(zmq::sockopt::sndhwm, kSendHighWaterMark);
    socket_.set(zmq::sockopt::linger, 200);
    endpoint_ = bind_socket(socket_, endpoint);
    thread_ = std::thread([this] { loop(); });
}

Publisher::~Publisher() { stop(); }

void Publisher::publish(v1::Frame&& frame) {
    Message m;
    m.frame = std::move(frame);
    queue_.push(std::move(m));
}

void Publisher::publish(v1::Event&& event) {
    Message m;
    m.is_event = true;
    m.event = std::move(event);
    queue_.push(std::move(m));
}

void Publisher::stop() {
    queue_.close();
    if (thread_.joinable()) thread_.join();
}

// Sequence numbers and drop counts are stamped here, in publishing order.
void Publisher::loop() {
    for (;;) {
        // Polling every few ms bounds the stream's latency and batches frames.
        auto m = queue_.pop(std::chrono::milliseconds(5));
        if (!m) {
            if (queue_.closed()) break;
            continue;
        }
        std::string payload;
        const char* topic;
        if (m->is_event) {
            m->event.set_seq(++seq_);
            payload = m->event.SerializeAsString();
            topic = "event";
        } else {
            m->frame.set_seq(++seq_);
            m->frame.set_dropped(queue_.dropped());
            payload = m->frame.SerializeAsString();
            topic = "frame";
        }
        // PUB never blocks: at the high-water mark ZeroMQ drops for that subscriber.
        socket_.send(zmq::buffer(std::string_view(topic)),
                     zmq::send_flags::sndmore | zmq::send_flags::dontwait);
        socket_.send(zmq::buffer(payload), zmq::send_flags::dontwait);
    }
    socket_.close();
}

}  // namespace gouge::service
