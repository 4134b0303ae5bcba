#include "core/preparation/preparation_estimate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace gouge {

namespace {
// Peak resident memory of gouge-bench preparing dry-1k and dry-16k (VmHWM,
// /usr/bin/time): 5.39 MB at 1062 grains, 16.8 MB at 16250, so 753 bytes per
// grain at the margin (docs/performance.md, "Preparing a large layer"): twice
// a stepping world's 361, since the laid-out world and the prepared one are
// both alive while the packing is handed over. The fixed part is the program.
constexpr double kPreparationBytesPerGrain = 753;
constexpr double kFixedBytes = 6e6;
// dry-1k came to rest after 86000 steps; the compaction's steps depend little
// on the layer's size (the layout is already near the dense fraction).
constexpr double kTypicalSteps = 9e4;
// Grain-steps per second of one thread on a large layer, on a quiet machine:
// dry-64k steps at about 3e7 (docs/performance.md), and the preparation's
// rebuilds while the grains grow cost more (200k grains: 9e6 on two threads
// beside a build). A second thread adds about 0.6 of one.
constexpr double kGrainStepsPerSecond = 2.5e7;
constexpr double kSecondThreadGain = 0.6;
}  // namespace

PreparationEstimate estimate_preparation(const Scene& scene) {
    PreparationEstimate e;
    e.grains = static_cast<long>(scene.grains.interior) + 2L * scene.wall_grains_per_row();
    e.bytes_per_grain = kPreparationBytesPerGrain;
    e.peak_bytes = kFixedBytes + kPreparationBytesPerGrain * static_cast<double>(e.grains);
    e.steps = std::min<double>(kTypicalSteps, static_cast<double>(scene.preparation.max_steps));
    return e;
}

double PreparationEstimate::seconds(int threads) const {
    const double speed = 1.0 + kSecondThreadGain * std::max(0, threads - 1);
    return static_cast<double>(grains) * steps / (kGrainStepsPerSecond * speed);
}

std::string bytes_text(double bytes) {
    char text[48];
    if (bytes >= 1e9)
        std::snprintf(text, sizeof text, "%.1f GB", bytes / 1e9);
    else
        std::snprintf(text, sizeof text, "%.0f MB", std::max(1.0, bytes / 1e6));
    return text;
}

std::string duration_text(double seconds) {
    char text[48];
    if (seconds < 90)
        std::snprintf(text, sizeof text, "%.0f s", std::max(1.0, seconds));
    else if (seconds < 5400)
        std::snprintf(text, sizeof text, "%.0f min", seconds / 60);
    else
        std::snprintf(text, sizeof text, "%.0f h %02.0f min", std::floor(seconds / 3600),
                      std::floor(std::fmod(seconds, 3600) / 60));
    return text;
}

}  // namespace gouge
