#pragma once
// The command socket while the server makes its layer ready (loads it, or
// prepares it: minutes for a large one). It is bound before, and a thread of
// its own answers it meanwhile: every command is refused with code
// "preparing" and how far the preparation is, except Shutdown and Stop,
// which end the preparation within a step, as SIGTERM does. So a client that
// connects early is told why nothing happens yet, and can stop it.
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>

#include "core/preparation/packing.h"
#include "service/command_server.h"

namespace gouge {

class PreparationDesk {
  public:
    // `stop_preparing`: set by a Shutdown or Stop (the preparation's hooks ask it).
    PreparationDesk(service::CommandServer& commands, std::atomic<bool>& stop_preparing)
        : thread_([this, &commands, &stop_preparing] {
              commands.serve_preparing([this] { return state(); }, stop_preparing, done_);
          }) {}
    ~PreparationDesk() { close(); }
    PreparationDesk(const PreparationDesk&) = delete;
    PreparationDesk& operator=(const PreparationDesk&) = delete;

    // A preparation begins, estimated to take `seconds`.
    void preparing(double seconds) {
        std::lock_guard<std::mutex> lock(mutex_);
        preparing_ = true;
        estimate_ = seconds;
        start_ = std::chrono::steady_clock::now();
    }
    // After each of its steps.
    void progress(const PreparationProgress& p) {
        std::lock_guard<std::mutex> lock(mutex_);
        stage_ = p.stage;
        steps_ = p.steps;
    }
    // The layer is ready, or will not be: the socket goes back to the caller's thread.
    void close() {
        done_.store(true);
        if (thread_.joinable()) thread_.join();
    }

  private:
    // "preparing the layer: compacting, step 1200, 14 s of about 95 s estimated (15 %)"
    std::string state() const {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!preparing_) return "loading the layer";
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
        std::ostringstream text;
        text << "preparing the layer: " << (stage_.empty() ? "starting" : stage_) << ", step "
             << steps_ << ", " << std::lround(seconds) << " s";
        if (estimate_ > 0)
            text << " of about " << std::lround(estimate_) << " s estimated ("
                 << std::min(99L, std::lround(100 * seconds / estimate_)) << " %)";
        return text.str();
    }

    mutable std::mutex mutex_;
    bool preparing_ = false;
    double estimate_ = 0;
    std::chrono::steady_clock::time_point start_;
    std::string stage_;
    long steps_ = 0;
    std::atomic<bool> done_{false};
    std::thread thread_;  // last: started once the rest is there
};

}  // namespace gouge
