#pragma once
// The simulation thread owns the Processor (and so the World). Commands come
// in through a locked queue; the thread takes them between steps, so they act
// at step boundaries while a run goes on. Replies go back to the I/O thread
// over an inproc PAIR socket, with the routing frames they came with.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "gouge.pb.h"
#include "service/processor.h"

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
    void stop();  // ends the thread after the current step
    // True once a Shutdown command was executed and its reply sent.
    bool finished() const { return finished_.load(); }

  private:
    void loop();
    void execute(std::deque<PendingCommand>& batch);

    Processor& processor_;
    zmq::socket_t replies_;
    std::mutex mutex_;
    std::condition_variable wake_;
    std::deque<PendingCommand> queue_;
    std::atomic<bool> has_commands_{false};
    std::atomic<bool> stop_{false};
    std::atomic<bool> finished_{false};
    std::thread thread_;
};

}  // namespace gouge::service
