#pragma once
// What the programs that prepare a layer do around it: refuse, before
// anything is allocated, a layer whose preparation would need more memory
// than the machine has available (with the estimate in the message), say
// what a large preparation will cost, and stop it when asked (a signal).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <string>

#include "core/preparation/preparation_estimate.h"
#include "io/machine.h"
#include "io/packing_cache.h"

namespace gouge {

// Layers estimated to prepare for longer than this are announced.
constexpr double kAnnouncePreparationSeconds = 10;

// `memory_limit`: the bytes the program may use (0: MemAvailable of
// /proc/meminfo). `stop`: set by a signal handler (nullptr: none).
inline PreparationHooks preparation_hooks(const std::function<void(const std::string&)>& log, int threads,
                                          double memory_limit, const std::atomic<bool>* stop) {
    PreparationHooks hooks;
    hooks.log = log;
    hooks.before_preparing = [log, threads, memory_limit](const Scene& scene) {
        const PreparationEstimate e = estimate_preparation(scene);
        const std::optional<double> available =
            memory_limit > 0 ? std::optional<double>(memory_limit) : memory_available_bytes();
        auto budget = [&] {
            return memory_limit > 0 ? "the --max-memory limit of " + bytes_text(*available)
                                    : "the " + bytes_text(*available) + " available (MemAvailable, /proc/meminfo)";
        };
        if (available && e.peak_bytes > *available) {
            const long fit = std::max(0L, static_cast<long>(scene.grains.interior * (*available / e.peak_bytes)));
            throw SceneError("grains.interior", std::to_string(scene.grains.interior),
                             "preparing this layer needs about " + bytes_text(e.peak_bytes) + " (about " +
                                 std::to_string(std::lround(e.bytes_per_grain)) + " bytes per grain, measured), more than " + budget() +
                                 "; about " + std::to_string(fit) +
                                 " interior grains would fit");
        }
        const double seconds = e.seconds(threads);
        if (log && seconds >= kAnnouncePreparationSeconds)
            log("preparing " + std::to_string(e.grains) + " grains: about " + bytes_text(e.peak_bytes) +
                " of memory" + (available ? " (" + budget() + ")" : std::string()) +
                " and about " + duration_text(seconds) + " on " + std::to_string(threads) +
                " thread(s), estimated; SIGINT or SIGTERM stops it");
    };
    if (stop) hooks.stop_requested = [stop] { return stop->load(); };
    return hooks;
}

// "8G", "512M", "300k" or bytes; 0 when the text is no size.
inline double parse_bytes(const std::string& text) {
    char* end = nullptr;
    const double x = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || !(x > 0)) return 0;
    const std::string unit(end);
    if (unit.empty() || unit == "B") return x;
    if (unit == "k" || unit == "K" || unit == "kB") return x * 1e3;
    if (unit == "M" || unit == "MB") return x * 1e6;
    if (unit == "G" || unit == "GB") return x * 1e9;
    return 0;
}

}  // namespace gouge
