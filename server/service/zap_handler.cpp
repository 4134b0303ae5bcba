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

void ZapHandler::limit_peers(zmq::context_t& context, zmq::socket_t& socket, int limit,
                             const std::string& domain) {
    socket.set(zmq::sockopt::zap_domain, domain);  // so that ZAP is asked, keys or not
    auto peers = std::make_unique<PeerCount>(context, socket, limit);
    std::lock_guard<std::mutex> lock(peers_mutex_);
    peers_ = std::move(peers);
    peers_domain_ = domain;
}

void ZapHandler::loop() {
    while (!stop_.load()) {
        PeerCount* peers = nullptr;
        {
            std::lock_guard<std::mutex> lock(peers_mutex_);
            peers = peers_.get();
        }
        zmq::pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0},
                                   {peers ? peers->events_handle() : nullptr, 0, ZMQ_POLLIN, 0}};
        try {
            // Short: the server's exit waits for this loop to see stop_.
            zmq::poll(items, peers ? 2 : 1, std::chrono::milliseconds(20));
            if (peers && (items[1].revents & ZMQ_POLLIN)) peers->update();
            if (items[0].revents & ZMQ_POLLIN) answer();
        } catch (const zmq::error_t& e) {
            if (e.num() == EINTR) continue;
            if (e.num() == ETERM) break;
            throw;
        }
    }
    socket_.close();
}

// Request frames: version, request id, domain, address, identity, mechanism,
// credentials...
std::string ZapHandler::refusal(const std::vector<zmq::message_t>& frames, std::string& status,
                                std::string& user) {
    status = "400";
    if (frames.size() < 6 || frames[0].to_string() != "1.0") {
        status = "500";
        return "malformed ZAP request";
    }
    if (!keys_dir_.empty()) {
        if (frames[5].to_string() != "CURVE" || frames.size() != 7 || frames[6].size() != 32)
            return "CURVE with a client key is required";
        const auto allowed = read_allowed_keys(keys_dir_, /*skip_bad=*/true);
        const auto it = allowed.find(frames[6].to_string());
        if (it == allowed.end()) return "key not allowed";
        user = user_id(it->second.role, it->second.name);
    }
    std::lock_guard<std::mutex> lock(peers_mutex_);
    if (peers_ && frames[2].to_string() == peers_domain_ && !peers_->admit()) {
        // The client sees only the code: 500 is the one that tells it
        // (a key refusal is 400; 300 would not reach it at all).
        status = "500";
        user.clear();
        return "at most " + std::to_string(peers_->limit()) + " peers at once";
    }
    status = "200";
    return "";
}

// Reply: version, request id, status code, status text, user id, metadata.
void ZapHandler::answer() {
    std::vector<zmq::message_t> frames;
    for (;;) {
        zmq::message_t part;
        if (!socket_.recv(part, zmq::recv_flags::none)) return;
        const bool more = part.more();
        frames.push_back(std::move(part));
        if (!more) break;
    }
    std::string status, user;
    std::string text = refusal(frames, status, user);
    if (text.empty()) text = "OK";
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
