#include "core/parallel/thread_pool.h"

#include <chrono>
#include <exception>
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
// How long a worker spins for the next job before it sleeps, when every
// thread has a core. Waking a sleeping worker is slow where the machine is
// virtual: measured here, the notify costs the caller 17 µs and the worker
// runs 37–42 µs later, so a worker must not fall asleep between the parallel
// loops of a run of steps, nor during the serial stages between them (a
// neighbour rebuild: 0.1–2 ms). An idle pool spins this long once, then sleeps.
constexpr double kSpinSecondsBeforeSleep = 5e-3;
// With more threads than cores: a few tens of µs (a spinning thread takes
// the core from one that has work).
constexpr double kSpinSecondsOversubscribed = 40e-6;
// Spin iterations for the caller waiting for the last parts of a job before it yields its core.
constexpr int kSpinsBeforeYield = 2000;
// The clock is read once per this many pauses.
constexpr int kPausesPerClockRead = 64;

std::uint32_t generation_of(std::uint64_t state) { return static_cast<std::uint32_t>(state >> 32); }
bool is_affine(std::uint64_t state) { return (state >> 31) & 1u; }
int part_count(std::uint64_t state) { return static_cast<int>((state >> 16) & 0x7fffu); }
}  // namespace

int ThreadPool::machine_threads() {
    const unsigned n = std::thread::hardware_concurrency();
    return n == 0 ? 1 : static_cast<int>(n);
}

ThreadPool::ThreadPool(int threads)
    : spin_seconds_(threads <= machine_threads() ? kSpinSecondsBeforeSleep : kSpinSecondsOversubscribed) {
    if (threads < 1 || threads > kMaxThreads)
        throw std::invalid_argument("thread count " + std::to_string(threads) + ": allowed 1 to " +
                                    std::to_string(kMaxThreads));
    claimed_by_.reset(new std::atomic<std::uint32_t>[threads]);
    for (int t = 0; t < threads; ++t) claimed_by_[t].store(0, std::memory_order_relaxed);
    workers_.reserve(threads - 1);
    for (int t = 1; t < threads; ++t) workers_.emplace_back([this, t] { work_loop(t); });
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

// Generations are compared as a difference, so that they may wrap.
static bool newer(std::uint32_t a, std::uint32_t b) { return static_cast<std::int32_t>(a - b) > 0; }

bool ThreadPool::claim_affine_part(int part, std::uint32_t generation) {
    std::uint32_t last = claimed_by_[part].load(std::memory_order_acquire);
    while (newer(generation, last))
        if (claimed_by_[part].compare_exchange_weak(last, generation, std::memory_order_acq_rel,
                                                    std::memory_order_acquire))
            return true;
    return false;
}

// Claims and runs parts of job `generation` until none is left (or the job
// is over: then the CAS fails on the generation). `self`: this thread's
// number, whose part of an affine job it tries first.
void ThreadPool::take_parts(std::uint32_t generation, int self) {
    std::uint64_t state = state_.load(std::memory_order_acquire);
    if (generation_of(state) != generation) return;
    if (is_affine(state)) {
        const int parts = part_count(state);
        for (int k = 0; k < parts; ++k) {
            const int part = (self + k) % parts;
            if (!claim_affine_part(part, generation)) continue;
            function_(context_, part);
            done_parts_.fetch_add(1, std::memory_order_release);
        }
        return;
    }
    for (;;) {
        if (generation_of(state) != generation) return;
        const int part = static_cast<int>(state & 0xffffu);
        if (part >= part_count(state)) return;
        if (!state_.compare_exchange_weak(state, state + 1, std::memory_order_acq_rel, std::memory_order_acquire))
            continue;
        function_(context_, part);
        done_parts_.fetch_add(1, std::memory_order_release);
        state = state_.load(std::memory_order_acquire);
    }
}

std::exception_ptr ThreadPool::run_prelude(PreludeFunction prelude, void* context) {
    try {
        prelude(context);
    } catch (...) {
        return std::current_exception();
    }
    return nullptr;
}

void ThreadPool::dispatch(int parts, bool affine, Function function, void* context, PreludeFunction prelude,
                          void* prelude_context) {
    function_ = function;
    context_ = context;
    if (parts > kMaxParts)
        throw std::invalid_argument("ThreadPool::run: " + std::to_string(parts) + " parts, at most " +
                                    std::to_string(kMaxParts));
    done_parts_.store(0, std::memory_order_relaxed);
    const std::uint32_t generation = generation_of(state_.load(std::memory_order_relaxed)) + 1;
    const std::uint64_t published = static_cast<std::uint64_t>(generation) << 32 |
                                    static_cast<std::uint64_t>(affine) << 31 |
                                    static_cast<std::uint64_t>(parts) << 16;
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
    // A prelude that throws must still let the job end before the error
    // leaves: the workers are running parts that read the caller's frame.
    const std::exception_ptr prelude_error = prelude ? run_prelude(prelude, prelude_context) : nullptr;
    take_parts(generation, 0);
    // Only parts another thread claimed and is still running are waited for.
    for (int spin = 0; done_parts_.load(std::memory_order_acquire) < parts; ++spin)
        if (spin < kSpinsBeforeYield) GOUGE_PAUSE();
        else std::this_thread::yield();  // that thread was descheduled: give it the core
    if (prelude_error) std::rethrow_exception(prelude_error);
}

void ThreadPool::work_loop(int self) {
    std::uint32_t seen = 0;
    for (;;) {
        std::uint32_t now = generation_of(state_.load(std::memory_order_acquire));
        const auto sleep_at = std::chrono::steady_clock::now() + std::chrono::duration<double>(spin_seconds_);
        for (int spin = 1; now == seen; ++spin) {
            GOUGE_PAUSE();
            now = generation_of(state_.load(std::memory_order_acquire));
            if (spin % kPausesPerClockRead == 0 && std::chrono::steady_clock::now() >= sleep_at) break;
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
        take_parts(now, self);
    }
}

}  // namespace gouge
