#pragma once
// Where Query replies are answered from: the simulation thread publishes, at
// a step boundary, one immutable view of what the waiting Queries asked for
// (observables, run status, state hash, the profiles and pressure asked), and
// the I/O thread answers every one of them from it. So a Query costs the step
// nothing of its own: however many are waiting, a view is built once, and no
// more often than QueryPacing allows (a flood waits a little longer for its
// replies instead of slowing the run). Nobody asking costs one relaxed
// atomic load a step.
//
// Each Query is numbered when it arrives; a view answers the Queries numbered
// up to its `through`, all of which had arrived when the simulation thread
// took their wishes (take()), so every reply reflects a step boundary after
// its Query arrived and every command sent before it: the same as when each
// Query was executed between steps.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>

#include "gouge.pb.h"

namespace gouge::service {

// What the Queries waiting for the next view asked for.
struct QueryWants {
    std::uint64_t through = 0;  // the last Query number these cover (0: none)
    std::set<int> profile_bins;
    bool pressure = false;
};

// One step boundary's answers; never changed once published.
struct QueryView {
    std::uint64_t through = 0;
    long step = 0;
    double time = 0;
    v1::QueryReply plain;  // observables, status, state hash, frames dropped
    std::map<int, v1::DepthProfiles> profiles;  // by bins, as asked
    std::optional<v1::PressureGrid> pressure;   // as asked, in a wet scene

    // The reply to one Query this view covers.
    v1::Reply reply_to(std::uint64_t request_id, const v1::QueryRequest& query) const;
};

// Serialized replies from one view. A flood is of plain Queries, whose
// replies differ only in request_id: their common part is serialized once
// and each reply is its own request_id followed by that part (protobuf
// merges concatenated messages), which halves the I/O thread's work a reply.
class QueryAnswers {
  public:
    explicit QueryAnswers(const QueryView& view);
    std::string bytes(std::uint64_t request_id, const v1::QueryRequest& query) const;

  private:
    const QueryView& view_;
    std::string plain_body_;
};

class QueryBoard {
  public:
    // I/O thread: registers a Query and returns its number.
    std::uint64_t ask(const v1::QueryRequest& query);
    // Simulation thread, once a step: has anyone asked since the last take()?
    bool asked() const { return asked_.load(std::memory_order_relaxed); }
    // Simulation thread: the wishes so far, cleared.
    QueryWants take();
    void publish(std::shared_ptr<const QueryView> view);
    // I/O thread: the latest view (null before the first).
    std::shared_ptr<const QueryView> latest() const;

  private:
    mutable std::mutex mutex_;
    std::uint64_t last_number_ = 0;
    QueryWants wants_;
    std::shared_ptr<const QueryView> latest_;
    std::atomic<bool> asked_{false};
};

// How often the simulation thread may build a view while a run steps: not
// again until twenty times the last build's time has passed (the views cost
// the run at most a twentieth), nor before kReplySpacing for each Query the
// last one answered (the I/O thread's answering, which the step does not see
// but which may share its core, stays as small a share: one client keeping
// 64 in flight gets a view every 19 ms, one asking back to back a reply
// within a millisecond). A Query arriving after a quiet spell is answered at
// the next step boundary, as before; between runs there is no step to
// protect and no pacing.
class QueryPacing {
  public:
    using Clock = std::chrono::steady_clock;
    static constexpr std::chrono::microseconds kReplySpacing{300};
    static constexpr int kCostFactor = 20;

    bool due(Clock::time_point now) const { return now >= next_; }
    // A view answering `queries` was built from `start` to `end`.
    void built(Clock::time_point start, Clock::time_point end, std::uint64_t queries);

  private:
    Clock::time_point next_{};
};

}  // namespace gouge::service
