// What two threads can gain on this machine at all, apart from the step's
// own code (docs/performance.md, "What the machine allows"):
//   sync       two threads doing equal pure arithmetic (a dependent
//              multiply-add chain) in two parallel loops of the project's
//              pool per step, against one thread doing both halves: the
//              ceiling set by the joins and the cores' jitter;
//   latency    when a worker starts after a job is published, and when the
//              caller sees the last part end;
//   cores      twelve independent 512-bit multiply-add chains (they fill one
//              core's FMA units) on one and two threads: about 2 on two
//              separate cores, about 1 on two hardware threads of one core;
//   bandwidth  streaming a = 0.5·a + b·c over arrays of a given size per
//              thread, one and two threads;
//   handover   one cache line written by each of two threads in turn: what
//              it costs to move a line the other core has just written,
//              which the step pays for every grain whose data crosses
//              between the threads (tens of ns between cores that share a
//              last-level cache, more between cores that do not).
// `build/machine_limits handover` runs that one alone (any of the names).
// Built by hand (not part of the project's build):
//   g++ -O2 -march=native -Iserver bench/machine_limits.cpp \
//       server/core/parallel/thread_pool.cpp -o build/machine_limits -pthread
//   build/machine_limits
#include <immintrin.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <cstdio>
#include <thread>
#include <vector>

#include "core/parallel/thread_pool.h"

namespace {
using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

double chain(int iterations, double x) {
    for (int i = 0; i < iterations; ++i) x = x * 1.0000001 + 1e-9;
    return x;
}

void sync(int iterations) {
    const int steps = 20000;
    volatile double sink = 0;
    auto t0 = Clock::now();
    for (int s = 0; s < steps; ++s)
        for (int loop = 0; loop < 2; ++loop) sink = sink + chain(2 * iterations, 1.0);
    const double one = seconds(t0, Clock::now());
    gouge::ThreadPool pool(2);
    double out[2];
    t0 = Clock::now();
    for (int s = 0; s < steps; ++s)
        for (int loop = 0; loop < 2; ++loop) {
            pool.run_affine([&](int p) { out[p] = chain(iterations, 1.0); });
            sink = sink + out[0] + out[1];
        }
    const double two = seconds(t0, Clock::now());
    std::printf("sync: %6.1f us of work per thread and step: one thread %.1f us, two %.1f us a step, gain %.2f\n",
                one / steps / 2 * 1e6, one / steps * 1e6, two / steps * 1e6, one / two);
}

void latency(int iterations) {
    gouge::ThreadPool pool(2);
    std::vector<double> start, end_seen;
    Clock::time_point started[2], ended[2];
    double out[2];
    for (int s = 0; s < 20000; ++s) {
        const auto t0 = Clock::now();
        pool.run_affine([&](int p) {
            started[p] = Clock::now();
            out[p] = chain(iterations, 1.0);
            ended[p] = Clock::now();
        });
        const auto t1 = Clock::now();
        start.push_back(seconds(t0, started[1]) * 1e6);
        end_seen.push_back(seconds(std::max(ended[0], ended[1]), t1) * 1e6);
        chain(iterations, out[0] + out[1]);  // the caller's serial work between loops
    }
    auto median = [](std::vector<double> v) {
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        return v[v.size() / 2];
    };
    std::printf("latency: a worker starts %.2f us after the job is published; the caller sees the last part end "
                "%.2f us after it does (medians)\n",
                median(start), median(end_seen));
}

double fma_chains(long n) {
    __m512d a[12];
    for (int k = 0; k < 12; ++k) a[k] = _mm512_set1_pd(1.0 + k * 1e-3);
    const __m512d m = _mm512_set1_pd(0.999999), c = _mm512_set1_pd(1e-7);
    for (long i = 0; i < n; ++i)
        for (int k = 0; k < 12; ++k) a[k] = _mm512_fmadd_pd(a[k], m, c);
    __m512d s = a[0];
    for (int k = 1; k < 12; ++k) s = _mm512_add_pd(s, a[k]);
    return _mm512_reduce_add_pd(s);
}

template <class Work>
double on_threads(int threads, Work work) {
    const auto t0 = Clock::now();
    if (threads == 1) {
        work();
    } else {
        std::thread other(work);
        work();
        other.join();
    }
    return seconds(t0, Clock::now());
}

// Nine alternations, each pair's gain: a virtual machine's two vCPUs need
// not stay on two separate cores of the host from one second to the next.
void cores() {
    volatile double sink = 0;
    const long n = 6000000;
    std::vector<double> gains;
    for (int r = 0; r < 9; ++r) {
        const double one = on_threads(1, [&] { sink = sink + fma_chains(n); });
        const double two = on_threads(2, [&] { sink = sink + fma_chains(n); });
        gains.push_back(2 * one / two);
    }
    std::vector<double> sorted = gains;
    std::sort(sorted.begin(), sorted.end());
    std::printf("cores: twelve FMA chains, gain of two threads over one: median %.2f, range %.2f-%.2f (9 pairs:",
                sorted[4], sorted.front(), sorted.back());
    for (double g : gains) std::printf(" %.2f", g);
    std::printf(")\n");
}

void stream(std::vector<double>& a, const std::vector<double>& b, const std::vector<double>& c, int repeats) {
    for (int r = 0; r < repeats; ++r)
        for (std::size_t i = 0; i < a.size(); ++i) a[i] = a[i] * 0.5 + b[i] * c[i];
}

void bandwidth() {
    for (std::size_t kib : {256, 2048, 8192, 65536}) {
        const std::size_t n = kib * 1024 / 24;
        const int repeats = static_cast<int>(std::max<std::size_t>(1, 2000000000 / (n * 24)));
        std::vector<double> a1(n, 1), b1(n, 1), c1(n, 1), a2(n, 1), b2(n, 1), c2(n, 1);
        auto t0 = Clock::now();
        stream(a1, b1, c1, repeats);
        const double one = seconds(t0, Clock::now());
        t0 = Clock::now();
        std::thread other([&] { stream(a2, b2, c2, repeats); });
        stream(a1, b1, c1, repeats);
        other.join();
        const double two = seconds(t0, Clock::now());
        const double bytes = 3.0 * 8 * n * repeats;
        std::printf("bandwidth: %6zu KiB per thread: one thread %.1f GB/s, two threads %.1f GB/s in all, gain %.2f\n",
                    kib, bytes / one / 1e9, 2 * bytes / two / 1e9, 2 * one / two);
    }
}

// Two threads hand a counter back and forth (each waits for the other's
// write, then writes): one hand-over is one line moved between the cores.
// Five rounds of 200000 hand-overs; the median round's ns per hand-over.
void handover() {
    alignas(64) std::atomic<long> turn{0};
    const long n = 200000;
    std::vector<double> ns;
    for (int round = 0; round < 5; ++round) {
        turn.store(0);
        auto player = [&](long parity) {
            for (long k = parity; k < 2 * n; k += 2) {
                while (turn.load(std::memory_order_acquire) != k) _mm_pause();
                turn.store(k + 1, std::memory_order_release);
            }
        };
        const auto t0 = Clock::now();
        std::thread other(player, 1);
        player(0);
        other.join();
        ns.push_back(seconds(t0, Clock::now()) / (2 * n) * 1e9);
    }
    std::sort(ns.begin(), ns.end());
    std::printf("handover: a cache line between two threads: %.0f ns a hand-over (median of 5, range %.0f-%.0f)\n",
                ns[2], ns.front(), ns.back());
}
}  // namespace

int main(int argc, char** argv) {
    auto wanted = [&](const char* name) {
        if (argc < 2) return true;
        for (int k = 1; k < argc; ++k)
            if (std::strcmp(argv[k], name) == 0) return true;
        return false;
    };
    if (wanted("sync"))
        for (int iterations : {3000, 10000, 20000}) sync(iterations);
    if (wanted("latency")) latency(3000);
    if (wanted("cores")) cores();
    if (wanted("bandwidth")) bandwidth();
    if (wanted("handover")) handover();
}
