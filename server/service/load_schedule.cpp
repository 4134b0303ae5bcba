#include "service/load_schedule.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace gouge::service {

double Ramp::value_at(long step) const {
    if (steps <= 0 || step >= start_step + steps) return to;
    if (step <= start_step) return from;
    const double fraction = static_cast<double>(step - start_step) / static_cast<double>(steps);
    return from + (to - from) * fraction;
}

LoadSchedule::LoadSchedule(const Loads& loads)
    : tau_{loads.tau, loads.tau, 0, 0},
      sigma_n_{loads.sigma_n, loads.sigma_n, 0, 0},
      p_inj_{loads.p_inj, loads.p_inj, 0, 0} {}

void LoadSchedule::change(long step, const double* tau, const double* sigma_n, const double* p_inj,
                          long ramp_steps) {
    auto start = [&](Ramp& r, const double* target) {
        if (!target) return;
        r = {r.value_at(step), *target, step, ramp_steps};
    };
    start(tau_, tau);
    start(sigma_n_, sigma_n);
    start(p_inj_, p_inj);
}

Loads LoadSchedule::at(long step) const {
    return {sigma_n_.value_at(step), tau_.value_at(step), p_inj_.value_at(step)};
}

bool LoadSchedule::ramping(long step) const {
    return !tau_.done_at(step) || !sigma_n_.done_at(step) || !p_inj_.done_at(step);
}

std::string LoadSchedule::serialize() const {
    std::ostringstream out;
    char buffer[128];
    for (const Ramp* r : {&tau_, &sigma_n_, &p_inj_}) {
        std::snprintf(buffer, sizeof buffer, "%a %a %ld %ld\n", r->from, r->to, r->start_step,
                      r->steps);
        out << buffer;
    }
    return out.str();
}

namespace {
// Far beyond any run, and start + steps cannot overflow.
constexpr long kMaxStep = 1L << 50;
}  // namespace

LoadSchedule LoadSchedule::deserialize(const std::string& text) {
    LoadSchedule s;
    std::istringstream in(text);
    for (Ramp* r : {&s.tau_, &s.sigma_n_, &s.p_inj_}) {
        std::string from, to;
        if (!(in >> from >> to >> r->start_step >> r->steps))
            throw std::runtime_error("corrupt load schedule record");
        r->from = std::strtod(from.c_str(), nullptr);
        r->to = std::strtod(to.c_str(), nullptr);
        if (!std::isfinite(r->from) || !std::isfinite(r->to) || r->start_step < 0 || r->steps < 0 ||
            r->start_step > kMaxStep || r->steps > kMaxStep)
            throw std::runtime_error("corrupt load schedule record (a ramp from " + from + " to " +
                                     to + " over " + std::to_string(r->steps) + " steps from step " +
                                     std::to_string(r->start_step) +
                                     "; finite loads and steps in [0, 2^50] allowed)");
    }
    return s;
}

}  // namespace gouge::service
