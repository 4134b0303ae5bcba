#pragma once
// What the simulation thread watches every step, on the top-wall motion only
// (a few scalars, so it costs nothing next to a step): the conditions that end
// a Run, and the motion events of SPEC §5 (slip event, failure, arrest).
#include <string>
#include <vector>

#include "gouge.pb.h"

namespace gouge::service {

struct MotionSample {
    long step = 0;
    double time = 0;      // [t0]
    double velocity = 0;  // top-wall v_x [d̄/t0]
    double slip = 0;      // [d̄]
    double dilation = 0;  // [d̄]
};

// Defaults of Condition thresholds and windows (documented in gouge.proto).
struct MotionThresholds {
    double failure_velocity = 1e-3;  // [d̄/t0]
    double failure_window = 50.0;    // [t0]
    double arrest_velocity = 1e-5;   // [d̄/t0]
    double arrest_window = 50.0;     // [t0]
    double steady_tolerance = 0.02;  // relative change of the mean velocity
    double steady_window = 100.0;    // [t0]
    double slip_velocity = 1e-4;     // slip-event threshold [d̄/t0]
};

// One Run stop condition; update() is called after every step.
class StopCondition {
  public:
    StopCondition(const v1::Condition& c, double dt, const MotionThresholds& defaults);
    bool update(const MotionSample& s);
    std::string name() const;

  private:
    v1::Condition::Kind kind_;
    double threshold_;
    long window_steps_;
    long count_ = 0;  // consecutive steps the instantaneous test held
    // Steady state: sums over the current and the previous window.
    double sum_ = 0, previous_mean_ = 0;
    bool have_previous_ = false;
};

struct MotionEvent {
    std::string kind;  // slip_event, failure, arrest
    std::string detail;
    double value = 0;
};

// Slip events (velocity above slip_velocity and back below half of it),
// failure (sustained sliding) and arrest (sustained rest after failure).
class MotionWatch {
  public:
    MotionWatch(double dt, const MotionThresholds& t);
    void set_slip_velocity(double v) { t_.slip_velocity = v; }
    double slip_velocity() const { return t_.slip_velocity; }
    // Appends the events of this step to `out`.
    void update(const MotionSample& s, std::vector<MotionEvent>& out);

  private:
    MotionThresholds t_;
    long failure_steps_, arrest_steps_;
    bool slipping_ = false, sliding_ = false;
    double slip_start_ = 0, peak_ = 0;
    long fast_ = 0, slow_ = 0;
};

}  // namespace gouge::service
