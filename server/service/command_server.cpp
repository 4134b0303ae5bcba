#include "service/command_server.h"

#include <vector>

#include "service/endpoint.h"
#include "service/protocol.h"
#include "service/roles.h"
#include "service/simulation_thread.h"
#include "service/validate.h"
#include "service/zap_handler.h"

namespace gouge::service {

namespace {
// ZeroMQ itself drops (and disconnects) anything far larger than our limit,
// so a hostile peer cannot make us buffer gigabytes.
constexpr std::int64_t kHardMessageLimit = 64 * static_cast<std::int64_t>(kMaxRequestBytes);
constexpr int kMaxQueuedRepliesPerPeer = 256;
// Queries waiting for the next view or for a run's end, from all peers together. A client waits
// for each reply or keeps a few dozen in flight, and a view comes 300 us per
// Query it answers (or at the end of a longer step), so only peers that send
// without reading meet the limit; what they hold here stays under 1 MB.
constexpr std::size_t kMaxWaitingQueries = 4096;
}  // namespace

CommandServer::CommandServer(zmq::context_t& context, const std::string& endpoint,
                             const KeyPair* curve, ZapHandler* admission, int max_peers)
    : router_(context, zmq::socket_type::router),
      replies_(context, zmq::socket_type::pair),
      authenticated_(curve != nullptr) {
    if (curve) make_curve_server(router_, *curve);
    router_.set(zmq::sockopt::maxmsgsize, kHardMessageLimit);
    router_.set(zmq::sockopt::linger, 1000);
    // Replies queued for one peer that does not read them: at most this
    // many, then ROUTER drops them. A client waits for each reply or keeps a
    // few dozen in flight; 10,000 let one that never read grow the server by
    // 716 MB in 8,000 Snapshot requests (256 of those: ~23 MB).
    router_.set(zmq::sockopt::sndhwm, kMaxQueuedRepliesPerPeer);
    if (admission && max_peers > 0)
        admission->limit_peers(context, router_, max_peers, "gouge-commands");
    endpoint_ = bind_socket(router_, endpoint);
    reply_endpoint_ = "inproc://gouge-replies";
    replies_.bind(reply_endpoint_);
}

void CommandServer::serve(SimulationThread& simulation, const std::atomic<bool>& stop) {
    zmq::pollitem_t items[] = {{router_.handle(), 0, ZMQ_POLLIN, 0},
                               {replies_.handle(), 0, ZMQ_POLLIN, 0}};
    while (!stop.load()) {
        try {
            zmq::poll(items, 2, poll_timeout());
        } catch (const zmq::error_t& e) {
            if (e.num() == EINTR) continue;  // a signal: the loop condition decides
            throw;
        }
        if (items[1].revents & ZMQ_POLLIN) forward_reply(simulation);
        if (items[0].revents & ZMQ_POLLIN) on_request(simulation);
        if (!parked_.empty()) release_parked(simulation, nullptr);  // waits that are over
        if (simulation.finished()) {
            // Shutdown executed: pass on the replies still in the pipe.
            while (replies_.get(zmq::sockopt::events) & ZMQ_POLLIN) forward_reply(simulation);
            return;
        }
    }
}

void CommandServer::forward_reply(SimulationThread& simulation) {
    zmq::message_t part;
    if (!replies_.recv(part, zmq::recv_flags::dontwait)) return;
    if (!part.more() && part.size() == 0) {  // a new view (a reply has a route)
        if (auto view = simulation.query_view()) answer_queries(simulation, *view);
        return;
    }
    for (;;) {
        const bool more = part.more();
        // Unroutable (the client is gone): ROUTER drops it, which is what we want.
        router_.send(part, more ? zmq::send_flags::sndmore : zmq::send_flags::dontwait);
        if (!more || !replies_.recv(part, zmq::recv_flags::dontwait)) return;
    }
}

void CommandServer::send(std::vector<zmq::message_t>& route, const v1::Reply& reply) {
    send(route, reply.SerializeAsString());
}

void CommandServer::send(std::vector<zmq::message_t>& route, const std::string& bytes) {
    for (zmq::message_t& part : route) router_.send(part, zmq::send_flags::sndmore);
    router_.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
}

void CommandServer::wait_for_view(SimulationThread& simulation,
                                  std::vector<zmq::message_t>&& route,
                                  const v1::Request& request) {
    std::optional<v1::Error> refusal = validate_query(request.query());
    if (!refusal && waiting_.size() + parked_.size() >= kMaxWaitingQueries)
        refusal = make_error("busy", "query", std::to_string(waiting_.size() + parked_.size()) + " waiting",
                             "at most " + std::to_string(kMaxWaitingQueries) +
                                 " Queries waiting for the next step boundary, from all "
                                 "clients: read the replies before asking again");
    if (refusal) {
        send(route, error_reply(request.request_id(), *refusal));
        return;
    }
    const std::uint64_t after_run = request.query().after_run();
    const auto view = simulation.query_view();
    if (after_run > 0 && !(view && view->plain.status().last_finished() >= after_run)) {
        parked_.push_back({std::chrono::steady_clock::now() + std::chrono::milliseconds(request.query().wait_ms()),
                           std::move(route), request});
        simulation.watch_run_ends();
        return;
    }
    const std::uint64_t number = simulation.ask(request.query());
    waiting_.push_back({number, std::move(route), request.request_id(), request.query()});
}

void CommandServer::answer_queries(SimulationThread& simulation, const QueryView& view) {
    const QueryAnswers answers(view);
    while (!waiting_.empty() && waiting_.front().number <= view.through) {
        WaitingQuery& q = waiting_.front();
        send(q.route, answers.bytes(q.request_id, q.query));
        waiting_.pop_front();
    }
    if (!parked_.empty()) release_parked(simulation, &view);
}

void CommandServer::release_parked(SimulationThread& simulation, const QueryView* view) {
    const auto now = std::chrono::steady_clock::now();
    const std::uint64_t finished = view ? view->plain.status().last_finished() : 0;
    std::vector<ParkedQuery> still;
    for (ParkedQuery& p : parked_) {
        if (finished >= p.request.query().after_run() || now >= p.deadline) {
            const std::uint64_t number = simulation.ask(p.request.query());
            waiting_.push_back({number, std::move(p.route), p.request.request_id(), p.request.query()});
        } else {
            still.push_back(std::move(p));
        }
    }
    parked_.swap(still);
}

std::chrono::milliseconds CommandServer::poll_timeout() const {
    auto timeout = std::chrono::milliseconds(100);
    const auto now = std::chrono::steady_clock::now();
    for (const ParkedQuery& p : parked_) {
        const auto left = std::chrono::ceil<std::chrono::milliseconds>(p.deadline - now);
        timeout = std::min(timeout, std::max(left, std::chrono::milliseconds(0)));
    }
    return timeout;
}

std::optional<CommandServer::Incoming> CommandServer::receive() {
    std::vector<zmq::message_t> parts;
    for (;;) {
        zmq::message_t part;
        if (!router_.recv(part, zmq::recv_flags::dontwait)) break;
        const bool more = part.more();
        parts.push_back(std::move(part));
        if (!more) break;
    }
    if (parts.size() < 2) return std::nullopt;  // no identity and payload: nothing to answer
    // [identity, (empty delimiter from REQ), payload]: the route is all but the last.
    Incoming in;
    std::vector<zmq::message_t>& route = in.route;
    route.push_back(std::move(parts[0]));
    std::size_t payload_index = 1;
    if (parts.size() >= 3 && parts[1].size() == 0) {
        route.push_back(std::move(parts[1]));
        payload_index = 2;
    }
    v1::Reply& error = in.error;
    std::optional<v1::Request>& request = in.request;
    if (parts.size() != payload_index + 1) {
        error = error_reply(
            0, make_error("bad_message", "<message>", std::to_string(parts.size()) + " frames",
                          "one payload frame (after an optional empty delimiter)"));
    } else {
        const zmq::message_t& payload = parts[payload_index];
        request = parse_request(payload.data(), payload.size(), error);
    }
    if (request && authenticated_) {
        // ZAP gave this connection "role/name"; every message carries it.
        const char* id = nullptr;
        try {
            id = parts[payload_index].gets("User-Id");
        } catch (const zmq::error_t&) {
        }
        const auto caller = parse_user_id(id ? id : "");
        std::optional<v1::Error> refusal;
        if (!caller)
            refusal = make_error("forbidden", command_name(*request), "(no key identity)",
                                 "a client key listed in the server's key directory");
        else
            refusal = check_role(*request, caller->role, caller->key_name);
        if (refusal) {
            error = error_reply(request->request_id(), *refusal);
            request.reset();
        } else {
            in.client = caller->key_name;
        }
    }
    return in;
}

void CommandServer::on_request(SimulationThread& simulation) {
    std::optional<Incoming> in = receive();
    if (!in) return;
    std::optional<v1::Request>& request = in->request;
    std::vector<zmq::message_t>& route = in->route;
    if (request && request->command_case() == v1::Request::kQuery) {
        wait_for_view(simulation, std::move(route), *request);
        return;
    }
    if (request) {
        simulation.submit({std::move(route), std::move(*request), std::move(in->client)});
        return;
    }
    send(route, in->error);
}

void CommandServer::serve_preparing(const std::function<std::string()>& state,
                                    std::atomic<bool>& stop_preparing,
                                    const std::atomic<bool>& done) {
    zmq::pollitem_t item{router_.handle(), 0, ZMQ_POLLIN, 0};
    while (!done.load()) {
        try {
            // Short: the server's start waits for this loop to see `done`.
            zmq::poll(&item, 1, std::chrono::milliseconds(10));
        } catch (const zmq::error_t& e) {
            if (e.num() == EINTR) continue;
            throw;
        }
        if (!(item.revents & ZMQ_POLLIN)) continue;
        std::optional<Incoming> in = receive();
        if (!in) continue;
        if (!in->request) {
            send(in->route, in->error);
            continue;
        }
        const v1::Request& r = *in->request;
        if (r.command_case() == v1::Request::kShutdown || r.command_case() == v1::Request::kStop) {
            // Without a layer there is nothing to serve: either ends the
            // preparation, and with it the server, as SIGTERM does.
            v1::Reply reply = ok_reply(r.request_id());
            reply.mutable_status()->set_state(v1::RunStatus::IDLE);
            stop_preparing.store(true);
            send(in->route, reply);  // before this thread is told it is done
            continue;
        }
        send(in->route,
             error_reply(r.request_id(),
                         make_error("preparing", command_name(r), state(),
                                    "shutdown or stop (which end the preparation, and the "
                                    "server); other commands once the layer is ready")));
    }
}

}  // namespace gouge::service
