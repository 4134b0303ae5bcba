#pragma once
// The I/O thread: a ROUTER socket for any number of clients. Malformed
// requests are refused here, without disturbing the simulation; valid ones go
// to the simulation thread, and its replies come back over an inproc PAIR and
// are routed to whoever asked. A client that vanished is simply not answered.
// With CURVE keys, each request's key (its ZAP user id) decides what it may
// do (service/roles.h); a command beyond the key's role is refused here.
#include <atomic>
#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <vector>
#include <string>
#include <zmq.hpp>

#include "gouge.pb.h"
#include "service/curve_keys.h"
#include "service/query_board.h"

namespace gouge::service {

class SimulationThread;
class ZapHandler;

class CommandServer {
  public:
    // `curve`: the server's key pair, or null for an unauthenticated socket
    // (every client may do everything: loopback only, see server_main).
    // `admission`: the context's ZAP handler, which then refuses handshakes
    // past `max_peers` connections at once (null: no limit).
    CommandServer(zmq::context_t& context, const std::string& endpoint,
                  const KeyPair* curve = nullptr, ZapHandler* admission = nullptr,
                  int max_peers = 0);
    const std::string& endpoint() const { return endpoint_; }
    const std::string& reply_endpoint() const { return reply_endpoint_; }

    // Serves until the simulation thread has executed Shutdown or `stop`
    // becomes true (signals).
    void serve(SimulationThread& simulation, const std::atomic<bool>& stop);
    // Serves while the layer is prepared, until `done`: Shutdown and Stop
    // are answered and set `stop_preparing` (the preparation asks it after
    // every step); every other command is refused with code "preparing" and
    // `state()` (how far the preparation is) as its value.
    void serve_preparing(const std::function<std::string()>& state,
                         std::atomic<bool>& stop_preparing, const std::atomic<bool>& done);

  private:
    struct WaitingQuery {
        std::uint64_t number;  // from SimulationThread::ask
        std::vector<zmq::message_t> route;
        std::uint64_t request_id;
        v1::QueryRequest query;
    };

    // A request as received: its route, and the request or the error reply
    // that refuses it (malformed, or beyond the key's role).
    struct Incoming {
        std::vector<zmq::message_t> route;
        std::optional<v1::Request> request;
        v1::Reply error;
        std::string client;  // the key's name ("" without keys)
    };
    std::optional<Incoming> receive();  // nothing when there is nothing to answer
    void on_request(SimulationThread& simulation);
    void forward_reply(SimulationThread& simulation);
    // A Query, or the error that refuses it (the client waits too far behind).
    void wait_for_view(SimulationThread& simulation, std::vector<zmq::message_t>&& route,
                       const v1::Request& request);
    void answer_queries(SimulationThread& simulation, const QueryView& view);
    // Queries waiting for a run's end (query.after_run) whose run has ended
    // in `view`, or whose wait is over, join the Queries waiting for the
    // next view: their replies are of a step boundary after that, as any
    // Query's.
    void release_parked(SimulationThread& simulation, const QueryView* view);
    std::chrono::milliseconds poll_timeout() const;
    void send(std::vector<zmq::message_t>& route, const v1::Reply& reply);
    void send(std::vector<zmq::message_t>& route, const std::string& bytes);

    zmq::socket_t router_;
    zmq::socket_t replies_;
    std::string endpoint_;
    std::string reply_endpoint_;
    bool authenticated_ = false;
    std::deque<WaitingQuery> waiting_;  // in the order of their numbers
    struct ParkedQuery {
        std::chrono::steady_clock::time_point deadline;
        std::vector<zmq::message_t> route;
        v1::Request request;
    };
    std::vector<ParkedQuery> parked_;  // waiting for a run's end
};

}  // namespace gouge::service
