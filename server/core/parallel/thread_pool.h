#pragma once
// A small persistent pool of std::threads for the parallel loops of one step.
//
// run(parts, task) calls task(part) once for every part in [0, parts) and
// returns when all are done; the calling thread works too. Which thread runs
// which part is not fixed, so a task's result must depend only on its part:
// every caller partitions its work by element or by fixed-size blocks, never
// by thread count (docs/decisions.md, "Threads with the same answer").
//
// run_affine(task) is run(size(), task) where part t goes to thread t when
// that thread is there to take it (the caller is thread 0): loops that split
// the grains the same way then find them in the same core's cache, and a
// part's time measures its thread's speed. A thread that comes late finds
// its part taken by one that had nothing left to do.
//
// Workers spin between runs (the next parallel loop of a step follows within
// microseconds, and waking a sleeping thread costs tens of µs on a virtual
// machine), then sleep on a condition variable so an idle or single-threaded
// server costs nothing. Plain std::thread, atomics and a mutex:
// ThreadSanitizer sees every synchronisation (libgomp's it does not).
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace gouge {

class ThreadPool {
public:
    // `threads` in all, the caller included (1: no worker, run() is a plain loop).
    explicit ThreadPool(int threads = 1);
    ~ThreadPool();
    ThreadPool(const ThreadPool&) = delete;
    ThreadPool& operator=(const ThreadPool&) = delete;

    int size() const { return static_cast<int>(workers_.size()) + 1; }

    template <class Task>
    void run(int parts, Task&& task) {
        if (parts <= 0) return;
        if (workers_.empty() || parts == 1) {
            for (int p = 0; p < parts; ++p) task(p);
            return;
        }
        dispatch(parts, false, [](void* context, int part) { (*static_cast<std::remove_reference_t<Task>*>(context))(part); },
                 &task);
    }

    template <class Task>
    void run_affine(Task&& task) {
        if (workers_.empty()) {
            task(0);
            return;
        }
        dispatch(size(), true, [](void* context, int part) { (*static_cast<std::remove_reference_t<Task>*>(context))(part); },
                 &task);
    }

    // run_affine(task), but the caller first runs prelude() while the
    // workers start on their parts; then it takes whatever parts are left,
    // its own if no worker has taken it. For serial work that can run beside
    // a parallel loop: the workers fill the time. prelude must not use the
    // pool. If it throws, every part still runs, then the error is rethrown.
    template <class Prelude, class Task>
    void run_affine_beside(Prelude&& prelude, Task&& task) {
        const PreludeFunction call = [](void* context) { (*static_cast<std::remove_reference_t<Prelude>*>(context))(); };
        void* const context = const_cast<void*>(static_cast<const void*>(&prelude));
        if (workers_.empty()) {
            const std::exception_ptr error = run_prelude(call, context);
            task(0);
            if (error) std::rethrow_exception(error);
            return;
        }
        dispatch(size(), true, [](void* context, int part) { (*static_cast<std::remove_reference_t<Task>*>(context))(part); },
                 &task, call, context);
    }

    // The largest thread count a scene or command line may ask for.
    static constexpr int kMaxThreads = 256;
    // The most parts one run() may have (they are counted in 15 bits).
    static constexpr int kMaxParts = 0x7fff;
    // The machine's hardware threads (at least 1).
    static int machine_threads();

private:
    using Function = void (*)(void*, int);
    using PreludeFunction = void (*)(void*);
    void dispatch(int parts, bool affine, Function function, void* context, PreludeFunction prelude = nullptr,
                  void* prelude_context = nullptr);
    // Runs a prelude, keeping what it throws for after the job.
    static std::exception_ptr run_prelude(PreludeFunction prelude, void* context);
    void work_loop(int self);
    void take_parts(std::uint32_t generation, int self);
    bool claim_affine_part(int part, std::uint32_t generation);

    std::vector<std::thread> workers_;
    // Spin this many seconds before sleeping: long when every thread has a
    // core, short when they outnumber the cores (a spinning thread would then
    // hold up one that has work).
    double spin_seconds_;
    // The current job, written before its generation is published in state_
    // (release) and read only by a thread that claimed one of its parts.
    Function function_ = nullptr;
    void* context_ = nullptr;
    // generation << 32 | affine << 31 | part count << 16 | next unclaimed
    // part, in one word: a part of a plain job is claimed by a CAS on all of
    // it, so a worker that wakes late can neither claim a part of the next
    // job with the last one's function nor compare against the next job's
    // part count (run() writes the next job only once every part of the last
    // one is done).
    std::atomic<std::uint64_t> state_{0};
    // Per part of an affine job: the generation of the last job that claimed
    // it. A claim succeeds only for a generation newer than that, so a late
    // worker holding an old generation never succeeds (every part of its job
    // was claimed before the next job was published).
    std::unique_ptr<std::atomic<std::uint32_t>[]> claimed_by_;
    std::atomic<int> done_parts_{0};
    std::atomic<bool> stopping_{false};
    std::atomic<int> sleepers_{0};
    std::mutex mutex_;
    std::condition_variable wake_;
};

// Splits [0, n) into `parts` contiguous ranges whose ends are multiples of
// `align` (except n): ranges of elementwise loops stay vector-aligned.
inline void range_of_part(int n, int parts, int part, int align, int& begin, int& end) {
    auto edge = [&](int p) {
        if (p >= parts) return n;
        const long raw = static_cast<long>(n) * p / parts;
        const int aligned = static_cast<int>(raw - raw % align);
        return aligned < n ? aligned : n;
    };
    begin = edge(part);
    end = edge(part + 1);
}

// How many ranges parallel_ranges splits [0, n) into on `pool`: one per
// thread, but none shorter than `min_per_part` (a loop whose work is less than
// the pool's cost of a parallel loop, about 1 µs, is faster on one thread).
inline int range_count(const ThreadPool& pool, int n, int min_per_part = 8) {
    return std::max(1, std::min(pool.size(), n / std::max(1, min_per_part)));
}

// body(part, begin, end) over the range_count(pool, n, min_per_part)
// contiguous ranges of [0, n) whose ends are multiples of 8, on the threads
// of the pool: for loops whose every element is independent of the others,
// with per-part results (reductions like max that do not depend on the order).
template <class Body>
void parallel_parts(ThreadPool& pool, int n, Body&& body, int min_per_part = 8) {
    const int parts = range_count(pool, n, min_per_part);
    pool.run(parts, [&](int part) {
        int begin, end;
        range_of_part(n, parts, part, 8, begin, end);
        if (begin < end) body(part, begin, end);
    });
}

// body(begin, end), the same ranges without their numbers.
template <class Body>
void parallel_ranges(ThreadPool& pool, int n, Body&& body, int min_per_part = 8) {
    parallel_parts(pool, n, [&](int, int begin, int end) { body(begin, end); }, min_per_part);
}

// The same on `pool` if there is one, else body(0, n) on the calling thread:
// for parts of the core that run with or without a pool.
template <class Body>
void parallel_ranges_or_serial(ThreadPool* pool, int n, Body&& body, int min_per_part = 8) {
    if (pool) parallel_ranges(*pool, n, body, min_per_part);
    else body(0, n);
}

}  // namespace gouge
