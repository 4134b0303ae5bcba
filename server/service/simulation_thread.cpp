#include "service/simulation_thread.h"

#include <chrono>

namespace gouge::service {

SimulationThread::SimulationThread(Processor& processor, zmq::context_t& context,
                                   const std::string& reply_endpoint)
    : processor_(processor), replies_(context, zmq::socket_type::pair) {
    replies_.connect(reply_endpoint);
    thread_ = std::thread([this] { loop(); });
}

SimulationThread::~SimulationThread() { stop(); }

void SimulationThread::submit(PendingCommand&& command) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        queue_.push_back(std::move(command));
        has_commands_.store(true, std::memory_order_release);
    }
    wake_.notify_one();
}

std::uint64_t SimulationThread::ask(const v1::QueryRequest& query) {
    const std::uint64_t number = board_.ask(query);
    // Taking the lock orders the wish before a waiting thread's next look.
    { std::lock_guard<std::mutex> lock(mutex_); }
    wake_.notify_one();
    return number;
}

void SimulationThread::watch_run_ends() {
    run_ends_watched_.store(true);
    { std::lock_guard<std::mutex> lock(mutex_); }  // as ask(): before a waiting thread's next look
    wake_.notify_one();
}

void SimulationThread::tell_run_end() {
    if (!run_ends_watched_.load(std::memory_order_relaxed) || processor_.last_finished() == run_end_told_)
        return;
    run_end_told_ = processor_.last_finished();
    QueryWants none;
    none.through = last_answered_;  // answers no Query that a view has not
    publish_query_view(none);
}

void SimulationThread::stop() {
    stop_.store(true);
    wake_.notify_one();
    if (thread_.joinable()) thread_.join();
}

void SimulationThread::execute(std::deque<PendingCommand>& batch) {
    for (PendingCommand& c : batch) {
        const std::string payload = processor_.handle(c.request, c.client).SerializeAsString();
        for (zmq::message_t& part : c.route) replies_.send(part, zmq::send_flags::sndmore);
        replies_.send(zmq::buffer(payload), zmq::send_flags::none);
    }
}

bool SimulationThread::query_due() const {
    return board_.asked() &&
           (!processor_.wants_to_step() || pacing_.due(QueryPacing::Clock::now()));
}

void SimulationThread::publish_query_view(const QueryWants& wants) {
    const auto start = QueryPacing::Clock::now();
    board_.publish(std::make_shared<const QueryView>(processor_.query_view(wants)));
    pacing_.built(start, QueryPacing::Clock::now(), wants.through - last_answered_);
    last_answered_ = wants.through;
    replies_.send(zmq::message_t(), zmq::send_flags::none);  // "a new view"
}

void SimulationThread::loop() {
    while (!stop_.load()) {
        tell_run_end();  // a run that just ended, or ended before anyone watched
        {
            std::unique_lock<std::mutex> lock(mutex_);
            if (!processor_.wants_to_step())
                wake_.wait_for(lock, std::chrono::milliseconds(100), [&] {
                    return !queue_.empty() || board_.asked() || stop_.load() ||
                           (run_ends_watched_.load() && processor_.last_finished() != run_end_told_);
                });
        }
        // The wishes before the commands: every command sent before a Query
        // taken here is then in the batch, and acts before its view is built.
        QueryWants wants;
        if (query_due()) wants = board_.take();
        std::deque<PendingCommand> batch;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            std::swap(batch, queue_);
            has_commands_.store(false, std::memory_order_relaxed);
        }
        execute(batch);
        if (processor_.shutdown_requested()) {
            finished_.store(true);
            break;
        }
        if (wants.through > 0) publish_query_view(wants);
        // Step until a command arrives or a view is due: one relaxed atomic
        // load per step, and a clock read while someone waits for a view.
        while (processor_.wants_to_step() && !has_commands_.load(std::memory_order_acquire) &&
               !query_due() && !stop_.load(std::memory_order_relaxed))
            processor_.step();
    }
    replies_.close();
}

}  // namespace gouge::service
