#pragma once
// What preparing a layer will cost, estimated before it starts: a layer too
// large for the machine is refused with the figure instead of growing for
// minutes and failing, and a long preparation is announced with its expected
// duration. From measured preparations (docs/performance.md, "Preparing a
// large layer"); the memory available is the program's to find, not the core's.
#include <string>

#include "core/scene/scene.h"

namespace gouge {

struct PreparationEstimate {
    long grains = 0;          // all grains, walls included
    double peak_bytes = 0;    // resident memory at the preparation's peak [bytes]
    double bytes_per_grain = 0;  // the measured margin it is made of
    double steps = 0;         // steps to a static packing, typical
    double seconds(int threads) const;  // wall time at the measured rate
};

PreparationEstimate estimate_preparation(const Scene& scene);

// "about 14 GB" / "about 3 h 20 min": for messages.
std::string bytes_text(double bytes);
std::string duration_text(double seconds);

}  // namespace gouge
