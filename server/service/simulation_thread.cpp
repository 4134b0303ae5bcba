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

void SimulationThread::loop() {
    while (!stop_.load()) {
        std::deque<PendingCommand> batch;
        {
            std::unique_lock<std::mutex> lock(mutex_);
            if (!processor_.wants_to_step())
                wake_.wait_for(lock, std::chrono::milliseconds(100),
                               [&] { return !queue_.empty() || stop_.load(); });
            std::swap(batch, queue_);
            has_commands_.store(false, std::memory_order_relaxed);
        }
        execute(batch);
        if (processor_.shutdown_requested()) {
            finished_.store(true);
            break;
        }
        // Step until a command arrives: one relaxed atomic load per step.
        while (processor_.wants_to_step() && !has_commands_.load(std::memory_order_acquire) &&
               !stop_.load(std::memory_order_relaxed))
            processor_.step();
    }
    replies_.close();
}

}  // namespace gouge::service
