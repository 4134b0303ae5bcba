#include "service/validate.h"

#include <cmath>

#include "core/load_check.h"
#include "service/protocol.h"

namespace gouge::service {

namespace {
constexpr double kMaxDuration = 1e12;  // [t0]

std::optional<v1::Error> invalid(const std::string& field, const std::string& value,
                                 const std::string& allowed) {
    return make_error("invalid_value", field, value, allowed);
}

std::optional<v1::Error> finite(const std::string& field, double v) {
    if (!std::isfinite(v)) return invalid(field, number_text(v), "a finite number");
    return std::nullopt;
}
}  // namespace

std::optional<v1::Error> validate_set_load(const v1::SetLoadRequest& r,
                                           const ValidationContext& c) {
    if (!r.has_tau() && !r.has_sigma_n() && !r.has_p_inj())
        return invalid("set_load", "(no load given)", "at least one of tau, sigma_n, p_inj");
    if (r.has_tau())
        if (auto e = finite("set_load.tau", r.tau())) return e;
    if (r.has_sigma_n())
        if (auto e = finite("set_load.sigma_n", r.sigma_n())) return e;
    if (r.has_p_inj())
        if (auto e = finite("set_load.p_inj", r.p_inj())) return e;
    if (auto e = finite("set_load.ramp", r.ramp())) return e;
    if (r.ramp() < 0 || r.ramp() > kMaxDuration)
        return invalid("set_load.ramp", number_text(r.ramp()), "0 ≤ ramp ≤ 1e12 t0");

    const Loads next{r.has_sigma_n() ? r.sigma_n() : c.target.sigma_n,
                     r.has_tau() ? r.tau() : c.target.tau, r.has_p_inj() ? r.p_inj() : c.target.p_inj};
    // The scene's own load rules (core/load_check.h), stated in E as the
    // protocol is. A rule broken by a load the request left alone was broken by
    // its new sigma_n, so that is the field named.
    const auto refusal = refuse_loads(*c.scene, next, r.allow_p_inj_at_or_above_sigma_n(), 1.0, "E");
    if (refusal) {
        const bool given = (refusal->load == "sigma_n" && r.has_sigma_n()) ||
                           (refusal->load == "tau" && r.has_tau()) ||
                           (refusal->load == "p_inj" && r.has_p_inj());
        std::string allowed = refusal->allowed;
        if (refusal->opening) allowed += ", and the request sets allow_p_inj_at_or_above_sigma_n";
        return given ? invalid("set_load." + refusal->load, number_text(refusal->value), allowed)
                     : invalid("set_load.sigma_n", number_text(next.sigma_n), allowed);
    }
    return std::nullopt;
}

std::optional<v1::Error> validate_run(const v1::RunRequest& r, const ValidationContext& c) {
    if (r.steps() < 0 || r.steps() > kMaxSteps)
        return invalid("run.steps", std::to_string(r.steps()), "0 ≤ steps ≤ 2^40");
    if (auto e = finite("run.duration", r.duration())) return e;
    if (r.duration() < 0 || r.duration() > kMaxDuration)
        return invalid("run.duration", number_text(r.duration()), "0 ≤ duration ≤ 1e12 t0");
    if (auto e = finite("run.max_duration", r.max_duration())) return e;
    if (r.max_duration() < 0 || r.max_duration() > kMaxDuration)
        return invalid("run.max_duration", number_text(r.max_duration()),
                       "0 ≤ max_duration ≤ 1e12 t0");
    if (r.steps() > 0 && r.duration() > 0)
        return invalid("run.duration", number_text(r.duration()), "not together with steps");
    if (r.steps() == 0 && r.duration() == 0 && r.until_size() == 0)
        return invalid("run", "(nothing given)", "steps > 0, duration > 0 or an until condition");
    if (r.duration() > 0 && r.duration() / c.dt > static_cast<double>(kMaxSteps))
        return invalid("run.duration", number_text(r.duration()), "at most 2^40 steps");
    // Every condition is checked after every step: 40,000 of them cut the
    // step rate to a fifth.
    if (r.until_size() > kMaxConditions)
        return invalid("run.until", std::to_string(r.until_size()) + " conditions",
                       "at most " + std::to_string(kMaxConditions) + " conditions per run");
    for (int k = 0; k < r.until_size(); ++k) {
        const v1::Condition& cond = r.until(k);
        const std::string field = "run.until[" + std::to_string(k) + "]";
        if (cond.kind() == v1::Condition::KIND_UNSPECIFIED ||
            !v1::Condition::Kind_IsValid(cond.kind()))
            return invalid(field + ".kind", std::to_string(cond.kind()),
                           "velocity_above, velocity_below, dilation_above, failure, arrest, "
                           "steady_state");
        if (auto e = finite(field + ".threshold", cond.threshold())) return e;
        if (auto e = finite(field + ".window", cond.window())) return e;
        if (cond.window() < 0 || cond.window() > kMaxDuration)
            return invalid(field + ".window", number_text(cond.window()), "0 ≤ window ≤ 1e12 t0");
        if (cond.kind() == v1::Condition::STEADY_STATE && cond.threshold() < 0)
            return invalid(field + ".threshold", number_text(cond.threshold()),
                           "a relative tolerance ≥ 0");
    }
    return std::nullopt;
}

std::optional<v1::Error> validate_query(const v1::QueryRequest& r) {
    if (r.profile_bins() < 0 || r.profile_bins() > kMaxProfileBins)
        return invalid("query.profile_bins", std::to_string(r.profile_bins()), "0 to 10000");
    if (r.after_run() > 0 && (r.wait_ms() < 1 || r.wait_ms() > kMaxQueryWaitMs))
        return invalid("query.wait_ms", std::to_string(r.wait_ms()),
                       "1 to 60000 ms with after_run (how long to wait for the run's end at most)");
    if (r.after_run() == 0 && r.wait_ms() != 0)
        return invalid("query.wait_ms", std::to_string(r.wait_ms()),
                       "0 without after_run (a Query without it is answered at the next step boundary)");
    return std::nullopt;
}

std::optional<v1::Error> validate_stream(const v1::StreamRequest& r, long grains) {
    if (r.every() < 0 || r.every() > kMaxSteps)
        return invalid("stream.every", std::to_string(r.every()),
                       "0 (unchanged) or 1 to 2^40 steps");
    // The bounds keep the recording within kMaxRecordBytesPerStep
    // (validate.h): series rows of 208 bytes every 5 steps or more, profile
    // rows of 40 bytes a bin (48 wet) no more often than every `bins` steps.
    if (r.record_every() < 0 || (r.record_every() > 0 && r.record_every() < kMinRecordEvery) ||
        r.record_every() > kMaxSteps)
        return invalid("stream.record_every", std::to_string(r.record_every()),
                       "0 (unchanged) or " + std::to_string(kMinRecordEvery) +
                           " to 2^40 steps (a series row is 208 bytes of run file)");
    if (r.profile_every() < -1 || (r.profile_every() > 0 && r.profile_every() < kMinProfileEvery) ||
        r.profile_every() > kMaxSteps)
        return invalid("stream.profile_every", std::to_string(r.profile_every()),
                       "-1 (never), 0 (unchanged) or " + std::to_string(kMinProfileEvery) +
                           " to 2^40 steps, and at least profile_bins");
    if (r.profile_bins() < 0 || r.profile_bins() > kMaxRecordedProfileBins)
        return invalid("stream.profile_bins", std::to_string(r.profile_bins()),
                       "0 (unchanged) to " + std::to_string(kMaxRecordedProfileBins));
    // A snapshot is ~170 bytes a grain: the spacing Snapshot's record obeys.
    const long spacing = recorded_snapshot_spacing(grains);
    if (r.has_snapshot_every() &&
        (r.snapshot_every() < 0 || (r.snapshot_every() > 0 && r.snapshot_every() < spacing) ||
         r.snapshot_every() > kMaxSteps))
        return invalid("stream.snapshot_every", std::to_string(r.snapshot_every()),
                       "0 (never) or " + std::to_string(spacing) + " to 2^40 steps (one recorded "
                       "snapshot per max(100, grains/4) steps; " + std::to_string(grains) +
                       " grains here)");
    for (int k = 0; k < r.fields_size(); ++k)
        if (r.fields(k) != "observables" && r.fields(k) != "contacts" && r.fields(k) != "profiles")
            return invalid("stream.fields[" + std::to_string(k) + "]", r.fields(k),
                           "observables, contacts, profiles");
    if (auto e = finite("stream.slip_velocity", r.slip_velocity())) return e;
    if (r.slip_velocity() < 0)
        return invalid("stream.slip_velocity", number_text(r.slip_velocity()), "≥ 0 d̄/t0");
    return std::nullopt;
}

std::optional<v1::Error> validate_path(const std::string& field, const std::string& path) {
    if (path.empty()) return invalid(field, "\"\"", "a file path");
    if (path.find('\0') != std::string::npos || path.size() > 4096)
        return invalid(field, "(" + std::to_string(path.size()) + " bytes)",
                       "a file path without NUL, at most 4096 bytes");
    return std::nullopt;
}

}  // namespace gouge::service
