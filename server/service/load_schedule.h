#pragma once
// Load changes in time (SPEC §3: stress steps are instantaneous unless a ramp
// is asked for). Each load component ramps linearly from the value in force
// when the change was accepted to its target over a whole number of steps.
// The value at a step depends only on integers and the recorded endpoints, so
// a replayed journal or a restored checkpoint reproduces it bit for bit.
#include <string>

#include "core/grains/walls.h"

namespace gouge::service {

struct Ramp {
    double from = 0, to = 0;  // [E]
    long start_step = 0;      // step boundary at which the ramp began
    long steps = 0;           // 0: a step change

    double value_at(long step) const;
    bool done_at(long step) const { return step >= start_step + steps; }
};

class LoadSchedule {
  public:
    explicit LoadSchedule(const Loads& loads);

    // Starts ramps of the given components (nullptr: unchanged) at `step`,
    // each from its current value.
    void change(long step, const double* tau, const double* sigma_n, const double* p_inj,
                long ramp_steps);
    // Loads in force for the step that starts at `step`.
    Loads at(long step) const;
    Loads target() const { return {sigma_n_.to, tau_.to, p_inj_.to}; }
    bool ramping(long step) const;

    // Exact text form for checkpoints (hex floats).
    std::string serialize() const;
    static LoadSchedule deserialize(const std::string& text);

  private:
    LoadSchedule() = default;
    Ramp tau_, sigma_n_, p_inj_;
};

}  // namespace gouge::service
