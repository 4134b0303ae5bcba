#include "service/zap_handler.h"

#include <vector>

#include "service/curve_keys.h"

namespace gouge::service {

ZapHandler::ZapHandler(zmq::context_t& context, std::string keys_dir)
    : socket_(context, zmq::socket_type::rep), keys_dir_(std::move(keys_dir)) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.bind("inproc://zeromq.zap.01");
    thread_ = std::thread([this] { loop(); });
}

ZapHandler::~ZapHandler() { stop(); }

void ZapHandler::stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
}

void ZapHandler::loop() {
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    while (!stop_.load()) {
        try {
            zmq::poll(&item, 1, std::chrono::milliseconds(100));
            if (item.revents & ZMQ_POLLIN) answer();
        } catch (const zmq::error_t& e) {
            if (e.num() == EINTR) continue;
            if (e.num() == ETERM) break;
            throw;
        }
    }
    socket_.close();
}

// Request: version, request id, domain, address, identity, mechanism,
// credentials...; reply: version, request id, status code, status text,
// user id, metadata.
void ZapHandler::answer() {
    std::vector<zmq::message_t> frames;
    for (;;) {
        zmq::message_t part;
        if (!socket_.recv(part, zmq::recv_flags::none)) return;
        const bool more = part.more();
        frames.push_back(std::move(part));
        if (!more) break;
    }
    std::string status = "400", text = "key not allowed", user;
    if (frames.size() < 6 || frames[0].to_string() != "1.0") {
        status = "500";
        text = "malformed ZAP request";
    } else if (frames[5].to_string() != "CURVE" || frames.size() != 7 || frames[6].size() != 32) {
        text = "CURVE with a client key is required";
    } else {
        const auto allowed = read_allowed_keys(keys_dir_, /*skip_bad=*/true);
        if (auto it = allowed.find(frames[6].to_string()); it != allowed.end()) {
            status = "200";
            text = "OK";
            user = user_id(it->second.role, it->second.name);
        }
    }
    (status == "200" ? accepted_ : refused_).fetch_add(1);
    const std::string request_id = frames.size() > 1 ? frames[1].to_string() : "";
    socket_.send(zmq::buffer(std::string_view("1.0")), zmq::send_flags::sndmore);
    socket_.send(zmq::buffer(request_id), zmq::send_flags::sndmore);
    socket_.send(zmq::buffer(status), zmq::send_flags::sndmore);
    socket_.send(zmq::buffer(text), zmq::send_flags::sndmore);
    socket_.send(zmq::buffer(user), zmq::send_flags::sndmore);
    socket_.send(zmq::buffer(std::string_view("")), zmq::send_flags::none);
}

}  // namespace gouge::service
