#pragma once
// A small persistent pool of std::threads for the parallel loops of one step.
//
// run(parts, task) calls task(part) once for every part in [0, parts) and
// returns when all are done; the calling thread works too. Which thread runs
// which part is not fixed, so a task's result must depend only on its part:
// every caller partitions its work by element or by fixed-size blocks, never
// by thread count (docs/decisions.md, "Threads with the same answer").
//
// Workers spin for a short while after each run (the next parallel loop of a
// step follows within microseconds), then sleep on a condition variable so an
// idle or single-threaded server costs nothing. Plain std::thread, atomics
// and a mutex: ThreadSanitizer sees every synchronisation (libgomp's it does
// not).
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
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
        dispatch(parts, [](void* context, int part) { (*static_cast<Task*>(context))(part); }, &task);
    }

    // The largest thread count a scene or command line may ask for.
    static constexpr int kMaxThreads = 256;
    // The most parts one run() may have (they are counted in 16 bits).
    static constexpr int kMaxParts = 0xffff;
    // The machine's hardware threads (at least 1).
    static int machine_threads();

private:
    using Function = void (*)(void*, int);
    void dispatch(int parts, Function function, void* context);
    void work_loop();
    void take_parts(std::uint32_t generation);

    std::vector<std::thread> workers_;
    // The current job, written before its generation is published in state_
    // (release) and read only by a thread that claimed one of its parts.
    Function function_ = nullptr;
    void* context_ = nullptr;
    // generation << 32 | part count << 16 | next unclaimed part, in one word:
    // a part is claimed by a CAS on all three, so a worker that wakes late can
    // neither claim a part of the next job with the last one's function nor
    // compare against the next job's part count (run() writes the next job
    // only once every part of the last one is done).
    std::atomic<std::uint64_t> state_{0};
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

// body(begin, end) over contiguous ranges of [0, n) on every thread of the
// pool: for loops whose every element is independent of the others (or
// reductions like max that do not depend on the order).
template <class Body>
void parallel_ranges(ThreadPool& pool, int n, Body&& body, int align = 8) {
    const int parts = pool.size() == 1 || n < 2 * align ? 1 : pool.size();
    pool.run(parts, [&](int part) {
        int begin, end;
        range_of_part(n, parts, part, align, begin, end);
        if (begin < end) body(begin, end);
    });
}

}  // namespace gouge
