#pragma once
// The --threads option of the programs that step a world: the command line
// wins, then the scene's integration.threads, then a default by layer size
// and the CPUs the process may use.
#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <string>

#include "core/parallel/thread_pool.h"
#include "core/scene/scene.h"
#include "io/machine.h"

namespace gouge {

// The value of --threads; exits with status 2 and a message naming the option,
// the value and what is allowed when it is not an integer in range.
inline int parse_threads_option(const std::string& text, const char* program) {
    char* end = nullptr;
    const long n = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || n < 1 || n > ThreadPool::kMaxThreads) {
        std::cerr << program << ": --threads " << text << ": expected an integer from 1 to "
                  << ThreadPool::kMaxThreads << "\n";
        std::exit(2);
    }
    return static_cast<int>(n);
}

// Layers from this many interior grains get every CPU the process may use by
// default; smaller ones one thread. Measured on 2 cores (docs/performance.md,
// "One run on both cores"): 2 threads gave 1.4x at 4k grains (1.2-1.3x wet),
// 1.6-1.8x at 16k and 64k, but 0.93x at 1k, where a step is too short for the
// pool. Two threads on one allowed CPU were 0.64x (dry-4k-sliding under
// taskset -c 1), hence the affinity mask and the cgroup quota, not the
// machine's core count.
constexpr int kAllCoresFromGrains = 4000;

struct ThreadChoice {
    int threads = 1;
    std::string source;  // why this count, for Info, the bench and logs
};

// cli: 0 when --threads was not given. `cpus`: what the process may use
// (io/machine.h's cpu_budget()).
inline ThreadChoice choose_threads(int cli, const Scene& scene, const CpuBudget& cpus) {
    if (cli > 0) return {cli, "--threads"};
    if (scene.integration.threads > 0) return {scene.integration.threads, "the scene's integration.threads"};
    if (scene.grains.interior < kAllCoresFromGrains)
        return {1, "one thread below " + std::to_string(kAllCoresFromGrains) + " interior grains"};
    return {std::min(cpus.cpus, ThreadPool::kMaxThreads), cpus.source};
}

}  // namespace gouge
