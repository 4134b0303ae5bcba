#pragma once
// The simulation thread owns the Processor (and so the World). Commands come
// in through a locked queue; the thread takes them between steps, so they act
// at step boundaries while a run goes on. Replies go back to the I/O thread
// over an inproc PAIR socket, with the routing frames they came with. Queries
// do not come through the queue: the thread publishes views for them
// (service/query_board.h) and tells the I/O thread of each new one with a
// single empty frame on the same PAIR.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "gouge.pb.h"
#include "service/processor.h"
#include "service/query_board.h"

namespace gouge::service {

struct PendingCommand {
    std::vector<zmq::message_t> route;  // ROUTER identity (+ empty delimiter)
    v1::Request request;
    std::string client;  // the sender's key name for the journal ("" without keys)
};

class SimulationThread {
  public:
    // `reply_endpoint`: an inproc endpoint already bound by the I/O thread.
    SimulationThread(Processor& processor, zmq::context_t& context,
                     const std::string& reply_endpoint);
    ~SimulationThread();

    void submit(PendingCommand&& command);
    // Registers a Query for the next view and returns its number (I/O thread).
    std::uint64_t ask(const v1::QueryRequest& query);
    // Someone waits for a run's end (I/O thread, query.after_run): from now
    // on, whenever a run has finished since the last such view, a view is
    // published (answering no Query) so that the waiting ones are looked at.
    void watch_run_ends();
    // The latest view (I/O thread; null before the first).
    std::shared_ptr<const QueryView> query_view() const { return board_.latest(); }
    void stop();  // ends the thread after the current step
    // True once a Shutdown command was executed and its reply sent.
    bool finished() const { return finished_.load(); }

  private:
    void loop();
    void execute(std::deque<PendingCommand>& batch);
    // Someone asked, and a view may be built now (QueryPacing).
    bool query_due() const;
    void publish_query_view(const QueryWants& wants);
    // A view for those waiting for a run's end, if one finished since the last.
    void tell_run_end();

    Processor& processor_;
    zmq::socket_t replies_;
    std::mutex mutex_;
    std::condition_variable wake_;
    std::deque<PendingCommand> queue_;
    std::atomic<bool> has_commands_{false};
    std::atomic<bool> stop_{false};
    std::atomic<bool> finished_{false};
    std::atomic<bool> run_ends_watched_{false};
    std::uint64_t run_end_told_ = 0;  // last_finished when the watchers were last told
    QueryBoard board_;
    QueryPacing pacing_;  // the simulation thread's alone, as is:
    std::uint64_t last_answered_ = 0;  // the `through` of the last view
    std::thread thread_;
};

}  // namespace gouge::service
