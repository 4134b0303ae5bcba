// Cost of one parallel loop of the step: the persistent pool of
// core/parallel/thread_pool.h against an OpenMP parallel for (GCC libgomp),
// on a loop of the size of a 1k-grain layer's kick (1062 grains, 3 columns).
// Built by hand (not part of the project's build):
//   g++ -O2 -march=native -fopenmp -Iserver bench/pool_overhead.cpp \
//       server/core/parallel/thread_pool.cpp -o build/pool_overhead -pthread
//   build/pool_overhead 2 200000
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "core/parallel/thread_pool.h"

namespace {
double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
void kick(int begin, int end, std::vector<double>& v, const std::vector<double>& f) {
    for (int i = begin; i < end; ++i) v[i] += 1e-9 * f[i];
}
}  // namespace

int main(int argc, char** argv) {
    const int threads = argc > 1 ? std::atoi(argv[1]) : 2;
    const int loops = argc > 2 ? std::atoi(argv[2]) : 200000;
    const int n = 3 * 1062;
    std::vector<double> v(n, 1.0), f(n, 1.0);
    for (int repeat = 0; repeat < 3; ++repeat) {
        auto t = std::chrono::steady_clock::now();
        for (int l = 0; l < loops; ++l) kick(0, n, v, f);
        const double serial = seconds_since(t) / loops;

        gouge::ThreadPool pool(threads);
        t = std::chrono::steady_clock::now();
        for (int l = 0; l < loops; ++l) gouge::parallel_ranges(pool, n, [&](int b, int e) { kick(b, e, v, f); });
        const double pooled = seconds_since(t) / loops;

        omp_set_num_threads(threads);
        t = std::chrono::steady_clock::now();
        for (int l = 0; l < loops; ++l) {
#pragma omp parallel for schedule(static)
            for (int i = 0; i < n; ++i) v[i] += 1e-9 * f[i];
        }
        const double omp = seconds_since(t) / loops;
        std::printf("threads %d: serial loop %.2f us, pool %.2f us, OpenMP %.2f us per loop\n", threads,
                    serial * 1e6, pooled * 1e6, omp * 1e6);
    }
    return v[0] > 0 ? 0 : 1;
}
