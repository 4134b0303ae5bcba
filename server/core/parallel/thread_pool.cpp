#include "core/parallel/thread_pool.h"

#include <stdexcept>
#include <string>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define GOUGE_PAUSE() _mm_pause()
#else
#define GOUGE_PAUSE() std::this_thread::yield()
#endif

namespace gouge {

namespace {
// Spin iterations before a worker sleeps (a few tens of µs): longer than the
// gap between two parallel loops of a step, far shorter than a scheduler tick,
// and short enough that a worker spinning on a shared machine costs little.
constexpr int kSpinsBeforeSleep = 2000;

std::uint32_t generation_of(std::uint64_t state) { return static_cast<std::uint32_t>(state >> 32); }
}  // namespace

int ThreadPool::machine_threads() {
    const unsigned n = std::thread::hardware_concurrency();
    return n == 0 ? 1 : static_cast<int>(n);
}

ThreadPool::ThreadPool(int threads) {
    if (threads < 1 || threads > kMaxThreads)
        throw std::invalid_argument("thread count " + std::to_string(threads) + ": allowed 1 to " +
                                    std::to_string(kMaxThreads));
    workers_.reserve(threads - 1);
    for (int t = 1; t < threads; ++t) workers_.emplace_back([this] { work_loop(); });
}

ThreadPool::~ThreadPool() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stopping_.store(true, std::memory_order_release);
        state_.fetch_add(std::uint64_t{1} << 32, std::memory_order_release);
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
}

// Claims and runs parts of job `generation` until none is left (or the job
// is over: then the CAS fails on the generation).
void ThreadPool::take_parts(std::uint32_t generation) {
    std::uint64_t state = state_.load(std::memory_order_acquire);
    for (;;) {
        if (generation_of(state) != generation) return;
        const int part = static_cast<int>(state & 0xffffu);
        const int parts = static_cast<int>((state >> 16) & 0xffffu);
        if (part >= parts) return;
        if (!state_.compare_exchange_weak(state, state + 1, std::memory_order_acq_rel, std::memory_order_acquire))
            continue;
        function_(context_, part);
        done_parts_.fetch_add(1, std::memory_order_release);
        state = state_.load(std::memory_order_acquire);
    }
}

void ThreadPool::dispatch(int parts, Function function, void* context) {
    function_ = function;
    context_ = context;
    if (parts > kMaxParts)
        throw std::invalid_argument("ThreadPool::run: " + std::to_string(parts) + " parts, at most " +
                                    std::to_string(kMaxParts));
    done_parts_.store(0, std::memory_order_relaxed);
    const std::uint32_t generation = generation_of(state_.load(std::memory_order_relaxed)) + 1;
    const std::uint64_t published =
        static_cast<std::uint64_t>(generation) << 32 | static_cast<std::uint64_t>(parts) << 16;
    if (sleepers_.load(std::memory_order_acquire) > 0) {
        // Under the mutex, so a worker between its check and its wait cannot miss it.
        {
            std::lock_guard<std::mutex> lock(mutex_);
            state_.store(published, std::memory_order_release);
        }
        wake_.notify_all();
    } else {
        state_.store(published, std::memory_order_release);
    }
    take_parts(generation);
    // Only parts another thread claimed and is still running are waited for.
    for (int spin = 0; done_parts_.load(std::memory_order_acquire) < parts; ++spin)
        if (spin < kSpinsBeforeSleep) GOUGE_PAUSE();
        else std::this_thread::yield();  // that thread was descheduled: give it the core
}

void ThreadPool::work_loop() {
    std::uint32_t seen = 0;
    for (;;) {
        std::uint32_t now = generation_of(state_.load(std::memory_order_acquire));
        for (int spin = 0; now == seen && spin < kSpinsBeforeSleep; ++spin) {
            GOUGE_PAUSE();
            now = generation_of(state_.load(std::memory_order_acquire));
        }
        if (now == seen) {
            std::unique_lock<std::mutex> lock(mutex_);
            sleepers_.fetch_add(1, std::memory_order_acq_rel);
            wake_.wait(lock, [&] { return generation_of(state_.load(std::memory_order_acquire)) != seen; });
            sleepers_.fetch_sub(1, std::memory_order_acq_rel);
            now = generation_of(state_.load(std::memory_order_acquire));
        }
        seen = now;
        if (stopping_.load(std::memory_order_acquire)) return;
        take_parts(now);
    }
}

}  // namespace gouge
