#include "service/conditions.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace gouge::service {

namespace {
long to_steps(double duration, double dt) {
    return std::max(1L, static_cast<long>(std::ceil(duration / dt - 1e-9)));
}
}  // namespace

StopCondition::StopCondition(const v1::Condition& c, double dt, const MotionThresholds& d)
    : kind_(c.kind()), threshold_(c.threshold()) {
    double window = c.window();
    switch (kind_) {
        case v1::Condition::FAILURE:
            if (threshold_ == 0) threshold_ = d.failure_velocity;
            if (window == 0) window = d.failure_window;
            break;
        case v1::Condition::ARREST:
            if (threshold_ == 0) threshold_ = d.arrest_velocity;
            if (window == 0) window = d.arrest_window;
            break;
        case v1::Condition::STEADY_STATE:
            if (threshold_ == 0) threshold_ = d.steady_tolerance;
            if (window == 0) window = d.steady_window;
            break;
        default:
            break;
    }
    window_steps_ = window > 0 ? to_steps(window, dt) : 1;
}

std::string StopCondition::name() const {
    std::string n = v1::Condition::Kind_Name(kind_);
    std::transform(n.begin(), n.end(), n.begin(), [](unsigned char c) { return std::tolower(c); });
    return n;
}

bool StopCondition::update(const MotionSample& s) {
    bool holds = false;
    switch (kind_) {
        case v1::Condition::VELOCITY_ABOVE:
        case v1::Condition::FAILURE:
            holds = s.velocity > threshold_;
            break;
        case v1::Condition::VELOCITY_BELOW:
            holds = s.velocity < threshold_;
            break;
        case v1::Condition::ARREST:
            // On |V|: a top wall ringing backwards after sliding has not stopped.
            holds = std::abs(s.velocity) < threshold_;
            break;
        case v1::Condition::DILATION_ABOVE:
            holds = s.dilation > threshold_;
            break;
        case v1::Condition::STEADY_STATE: {
            // Mean velocities of consecutive windows agree within the tolerance
            // (with a floor so that a layer at rest counts as steady).
            sum_ += s.velocity;
            if (++count_ < window_steps_) return false;
            const double mean = sum_ / static_cast<double>(window_steps_);
            const bool steady = have_previous_ && std::abs(mean - previous_mean_) <=
                                                      threshold_ * std::max(std::abs(mean), 1e-7);
            previous_mean_ = mean;
            have_previous_ = true;
            sum_ = 0;
            count_ = 0;
            return steady;
        }
        default:
            return false;
    }
    count_ = holds ? count_ + 1 : 0;
    return count_ >= window_steps_;
}

MotionWatch::MotionWatch(double dt, const MotionThresholds& t)
    : t_(t),
      failure_steps_(to_steps(t.failure_window, dt)),
      arrest_steps_(to_steps(t.arrest_window, dt)) {}

void MotionWatch::update(const MotionSample& s, std::vector<MotionEvent>& out) {
    const double v = s.velocity;
    if (!slipping_ && v > t_.slip_velocity) {
        slipping_ = true;
        slip_start_ = s.slip;
        peak_ = v;
    } else if (slipping_) {
        peak_ = std::max(peak_, v);
        if (v < 0.5 * t_.slip_velocity) {
            slipping_ = false;
            std::ostringstream d;
            d << "peak velocity " << peak_ << " d̄/t0";
            out.push_back({"slip_event", d.str(), s.slip - slip_start_});
        }
    }
    fast_ = v > t_.failure_velocity ? fast_ + 1 : 0;
    slow_ = std::abs(v) < t_.arrest_velocity ? slow_ + 1 : 0;  // as Condition ARREST
    if (!sliding_ && fast_ >= failure_steps_) {
        sliding_ = true;
        out.push_back({"failure", "sustained sliding", v});
    } else if (sliding_ && slow_ >= arrest_steps_) {
        sliding_ = false;
        out.push_back({"arrest", "|velocity| below threshold", v});
    }
}

}  // namespace gouge::service
