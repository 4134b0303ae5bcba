#include "service/processor.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "core/grains/contacts.h"
#include "core/scene/accuracy_preset.h"
#include "core/load_check.h"
#include "core/observe.h"
#include "core/fluid/coupling.h"
#include "core/fluid/model_choice.h"
#include "service/convert.h"
#include "service/protocol.h"
#include "service/validate.h"

namespace gouge::service {

namespace {
// A run given only stop conditions is capped at this simulated time [t0].
constexpr double kDefaultMaxDuration = 1e6;

long steps_for(double duration, double dt) {
    return std::max(1L, static_cast<long>(std::ceil(duration / dt - 1e-9)));
}
}  // namespace

Processor::Processor(World world, Outputs& outputs, ServiceInfo info)
    : world_(std::make_unique<World>(std::move(world))),
      out_(outputs),
      info_(std::move(info)),
      schedule_(world_->loads()),
      watch_(world_->dt(), thresholds_) {}

v1::Reply Processor::ok_reply(const v1::Request& request) const {
    v1::Reply reply = service::ok_reply(request.request_id());
    reply.set_step(world_->step_count());
    reply.set_time(world_->time());
    return reply;
}

v1::Reply Processor::handle(const v1::Request& request, const std::string& client) {
    v1::Reply reply = ok_reply(request);
    // Journal before executing so that the row carries the step at which the
    // command took effect and, for a restore, precedes the state it brings.
    const long step = world_->step_count();
    const double time = world_->time();
    if (auto error = execute(request, reply)) {
        v1::Reply refused = error_reply(request.request_id(), *error);
        refused.set_step(step);
        refused.set_time(time);
        return refused;
    }
    // Info and Query change nothing and come by the thousand (Client.wait
    // polls with Query): journaling them let a query flood grow the run file
    // and the recorder's memory without bound.
    if (request.command_case() == v1::Request::kInfo ||
        request.command_case() == v1::Request::kQuery)
        return reply;
    JournalRow row{step, time, request.request_id(), command_name(request), {}, client,
                   series_rows_, 0};
    // What a checkpoint holds, or a restore brought: a replay refuses a
    // checkpoint that has changed since.
    if (request.command_case() == v1::Request::kCheckpoint) row.state_hash = reply.checkpoint().state_hash();
    if (request.command_case() == v1::Request::kRestore) row.state_hash = reply.restore().state_hash();
    google::protobuf::util::JsonPrintOptions options;
    options.preserve_proto_field_names = true;
    (void)google::protobuf::util::MessageToJsonString(request, &row.request, options);
    out_.journal(std::move(row));
    return reply;
}

std::optional<v1::Error> Processor::execute(const v1::Request& request, v1::Reply& reply) {
    switch (request.command_case()) {
        case v1::Request::kInfo:
            info(reply);
            return std::nullopt;
        case v1::Request::kSetLoad:
            return set_load(request.set_load(), reply);
        case v1::Request::kRun:
            return start_run(request.run(), reply);
        case v1::Request::kPause:
            paused_ = true;
            fill_status(reply.mutable_status());
            return std::nullopt;
        case v1::Request::kResume:
            paused_ = false;
            fill_status(reply.mutable_status());
            return std::nullopt;
        case v1::Request::kStop:
            end_run("stopped");
            fill_status(reply.mutable_status());
            return std::nullopt;
        case v1::Request::kQuery:
            if (auto e = validate_query(request.query())) return e;
            query(request.query(), reply.mutable_query());
            return std::nullopt;
        case v1::Request::kSnapshot:
            return snapshot(request.snapshot(), reply);
        case v1::Request::kCheckpoint: {
            const std::string& name = request.checkpoint().path();
            auto target = info_.data_dir.open_for_write("checkpoint.path", name);
            if (auto* e = std::get_if<v1::Error>(&target)) return *e;
            try {
                save_checkpoint(std::get<DataDir::WriteTarget>(target), name);
            } catch (const std::exception& e) {
                return make_error("io_error", "checkpoint.path", name,
                                  std::string("a writable name (") + e.what() + ")");
            }
            reply.mutable_checkpoint()->set_path(name);
            reply.mutable_checkpoint()->set_state_hash(world_->state_hash());
            return std::nullopt;
        }
        case v1::Request::kRestore: {
            const std::string& name = request.restore().path();
            auto file = info_.data_dir.open_for_read("restore.path", name);
            if (auto* e = std::get_if<v1::Error>(&file)) return *e;
            try {
                restore_checkpoint(std::get<UniqueFd>(file).get(), name);
            } catch (const std::exception& e) {
                return make_error(
                    "io_error", "restore.path", name,
                    std::string("a readable checkpoint written by Checkpoint (") + e.what() + ")");
            }
            reply.set_step(world_->step_count());
            reply.set_time(world_->time());
            reply.mutable_restore()->set_path(name);
            reply.mutable_restore()->set_state_hash(world_->state_hash());
            reply.mutable_restore()->set_scene_name(world_->scene().name);
            return std::nullopt;
        }
        case v1::Request::kStream:
            return stream(request.stream(), reply);
        case v1::Request::kShutdown:
            end_run("shutdown");
            shutdown_ = true;
            fill_status(reply.mutable_status());
            return std::nullopt;
        case v1::Request::COMMAND_NOT_SET:
            break;
    }
    return make_error("unknown_command", "command", std::to_string(request.command_case()),
                      "a command of gouge.proto");
}

void Processor::info(v1::Reply& reply) const {
    const Scene& s = world_->scene();
    v1::InfoReply* i = reply.mutable_info();
    i->set_server_version(server_version());
    i->set_protocol(v1::PROTOCOL_VERSION);
    i->set_scene_name(s.name);
    i->set_scene_json(scene_to_json(s));
    i->set_scene_written_in_si(s.written_in_si);
    to_proto(s.units, i->mutable_units());
    i->set_dt(world_->dt());
    i->set_grains(world_->grains().size());
    i->set_interior_grains(world_->grains().n_interior);
    i->set_box_length(world_->box_length());
    i->set_wet(s.fluid.has_value());
    if (s.fluid) {
        const FluidModelChoice choice = assess_fluid_model(*world_);
        i->set_fluid_model(choice.model);
        i->set_diffusion_over_momentum(choice.ratio);
        i->set_fluid_model_note(choice.note);
        i->set_fluid_model_poor(choice.poor);
    }
    // The preset the knobs in force are, not the one the scene named.
    const PresetMatch match = match_accuracy_preset(s);
    if (match.preset) i->set_accuracy_preset(match.preset->name);
    if (match.measured_here) i->set_accuracy_measured(match.preset->measured);
    i->set_c_dt(s.integration.c_dt);
    if (s.fluid) {
        i->set_n_f(s.fluid->n_f);
        i->set_fluid_coupling(s.fluid->coupling);
    }
    i->set_time_knobs(match.summary);
    i->set_threads(world_->threads());
    i->set_threads_source(info_.threads_source);
    i->set_pub_endpoint(info_.pub_endpoint);
    i->set_run_file(info_.run_file);
    i->set_run_file_previous(info_.run_file_previous);
    i->set_recording_stopped(out_.recording_stopped());
    for (const char* c : {"ramp", "until.velocity_above", "until.velocity_below",
                          "until.dilation_above", "until.failure", "until.arrest",
                          "until.steady_state", "profiles", "snapshot", "checkpoint", "pause", "query.after_run"})
        i->add_capabilities(c);
    to_proto(world_->loads(), i->mutable_loads());
}

ValidationContext Processor::validation_context() const {
    return {schedule_.target(), &world_->scene(), world_->dt()};
}

std::optional<v1::Error> Processor::set_load(const v1::SetLoadRequest& r, v1::Reply& reply) {
    const long step = world_->step_count();
    const ValidationContext context = validation_context();
    if (auto e = validate_set_load(r, context)) return e;
    const long ramp_steps = r.ramp() > 0 ? steps_for(r.ramp(), world_->dt()) : 0;
    const Loads from = schedule_.at(step);
    const double tau = r.tau(), sigma_n = r.sigma_n(), p_inj = r.p_inj();
    schedule_.change(step, r.has_tau() ? &tau : nullptr, r.has_sigma_n() ? &sigma_n : nullptr,
                     r.has_p_inj() ? &p_inj : nullptr, ramp_steps);
    world_->set_loads(schedule_.at(step));
    v1::SetLoadReply* out = reply.mutable_set_load();
    to_proto(from, out->mutable_from());
    to_proto(schedule_.target(), out->mutable_target());
    out->set_ramp_steps(ramp_steps);
    // The detail names each load the request set, from → to in E, so an event
    // log read alone says what changed; the value is the ramp duration [t0].
    std::string detail;
    const Loads target = schedule_.target();
    auto short_text = [](double x) {
        std::ostringstream out;
        out.precision(6);  // for reading; the exact values are in the event's loads
        out << x;
        return out.str();
    };
    auto change = [&](const char* name, bool given, double was, double now) {
        if (!given) return;
        detail += (detail.empty() ? "" : ", ") + std::string(name) + " " + short_text(was) + " → " +
                  short_text(now) + " E";
    };
    change("tau", r.has_tau(), from.tau, target.tau);
    change("sigma_n", r.has_sigma_n(), from.sigma_n, target.sigma_n);
    change("p_inj", r.has_p_inj(), from.p_inj, target.p_inj);
    detail += ramp_steps ? ", ramp over " + std::to_string(ramp_steps) + " steps" : ", step change";
    emit("load_changed", detail, ramp_steps * world_->dt());
    return std::nullopt;
}

std::optional<v1::Error> Processor::start_run(const v1::RunRequest& r, v1::Reply& reply) {
    const ValidationContext context = validation_context();
    if (auto e = validate_run(r, context)) return e;
    if (run_.active) finish_run("superseded");
    Run run;
    run.active = true;
    run.id = next_run_id_++;
    run.start_step = world_->step_count();
    if (r.steps() > 0) {
        run.max_steps = r.steps();
        run.bound_reason = "steps";
    } else if (r.duration() > 0) {
        run.max_steps = steps_for(r.duration(), world_->dt());
        run.bound_reason = "duration";
    } else {
        const double cap = r.max_duration() > 0 ? r.max_duration() : kDefaultMaxDuration;
        run.max_steps = std::min(kMaxSteps, steps_for(cap, world_->dt()));
        run.bound_reason = "max_duration";
    }
    for (const v1::Condition& c : r.until()) run.until.emplace_back(c, world_->dt(), thresholds_);
    run.continued = r.continued();
    run_ = std::move(run);
    reply.mutable_run()->set_run_id(run_.id);
    reply.mutable_run()->set_start_step(run_.start_step);
    reply.mutable_run()->set_max_steps(run_.max_steps);
    if (!continuation_open_) emit("run_started", std::to_string(run_.max_steps) + " steps at most");
    continuation_open_ = false;
    return std::nullopt;
}

void Processor::fill_status(v1::RunStatus* s) const {
    s->set_state(run_.active ? (paused_ ? v1::RunStatus::PAUSED : v1::RunStatus::RUNNING)
                             : v1::RunStatus::IDLE);
    s->set_run_id(run_.id);
    s->set_steps_done(run_.done);
    s->set_max_steps(run_.max_steps);
    s->set_last_finished(last_finished_);
    s->set_last_reason(last_reason_);
    s->set_last_end_step(last_end_step_);
}

void Processor::query(const v1::QueryRequest& r, v1::QueryReply* q) const {
    to_proto(observe(*world_), q->mutable_observables());
    fill_status(q->mutable_status());
    if (r.profile_bins() > 0)
        to_proto(depth_profiles(*world_, r.profile_bins()), q->mutable_profiles());
    if (r.pressure()) {
        v1::PressureGrid grid;  // set only where there is a field: a dry reply has none
        if (pressure_grid(&grid)) *q->mutable_pressure() = std::move(grid);
    }
    // The hash walks every byte of the state (~0.1 ms for 300 grains, more
    // than ten steps): computed for every Query of a running layer it let a
    // Query flood slow the run by a tenth. A moving state's hash is stale on
    // arrival anyway, so it is given only while the layer stands still (no
    // run, or paused); 0 otherwise.
    if (!wants_to_step()) q->set_state_hash(world_->state_hash());
    q->set_frames_dropped(out_.frames_dropped());
}

std::optional<PressureField> Processor::pressure_field() const {
    const Coupling* fluid = world_->coupling();
    return fluid ? fluid->pressure_field() : std::nullopt;
}

bool Processor::pressure_grid(v1::PressureGrid* grid) const {
    const std::optional<PressureField> f = pressure_field();
    if (!f) return false;
    grid->set_nx(f->nx);
    grid->set_nz(f->nz);
    grid->set_spacing(f->dx);
    grid->set_spacing_z(f->dz);
    grid->set_z0(f->z0);
    *grid->mutable_row_z() = {f->row_z.begin(), f->row_z.end()};
    *grid->mutable_pressure() = {f->pressure.begin(), f->pressure.end()};
    *grid->mutable_porosity() = {f->porosity.begin(), f->porosity.end()};
    *grid->mutable_permeability() = {f->permeability.begin(), f->permeability.end()};
    return true;
}

QueryView Processor::query_view(const QueryWants& wants) const {
    QueryView view;
    view.through = wants.through;
    view.step = world_->step_count();
    view.time = world_->time();
    query(v1::QueryRequest(), &view.plain);
    for (int bins : wants.profile_bins) to_proto(depth_profiles(*world_, bins), &view.profiles[bins]);
    if (wants.pressure) {
        v1::PressureGrid grid;
        if (pressure_grid(&grid)) view.pressure = std::move(grid);
    }
    return view;
}

// The whole picture at this step, ordered by grain id: the grains, the
// touching pairs with their forces and, in a wet scene, the pressure grid.
SnapshotColumns Processor::snapshot_columns() const {
    const Grains& g = world_->grains();
    std::vector<int> order(g.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return g.id[a] < g.id[b]; });
    SnapshotColumns columns;
    columns.step = world_->step_count();
    columns.time = world_->time();
    const std::pair<const char*, const std::vector<double>*> named[] = {
        {"x", &g.x},         {"z", &g.z},         {"vx", &g.vx},        {"vz", &g.vz},
        {"theta", &g.theta}, {"omega", &g.omega}, {"radius", &g.radius}};
    for (const auto& [name, column] : named) {
        std::vector<double>& c = columns.columns[name];
        for (int i : order) c.push_back((*column)[i]);
    }
    for (int i : order) {
        columns.id.push_back(g.id[i]);
        columns.kind.push_back(static_cast<int>(g.kind[i]));
    }
    for (const ContactForce& c :
         contact_forces(g, world_->neighbours(), world_->law(), world_->box_length())) {
        columns.contact_i.push_back(c.id_i);
        columns.contact_j.push_back(c.id_j);
        columns.contact_normal.push_back(c.normal);
        columns.contact_tangential.push_back(c.tangential);
    }
    if (std::optional<PressureField> f = pressure_field()) {
        columns.pressure_nx = f->nx;
        columns.pressure_nz = f->nz;
        columns.pressure_dx = f->dx;
        columns.pressure_dz = f->dz;
        columns.pressure_z0 = f->z0;
        columns.pressure = std::move(f->pressure);
    }
    return columns;
}

// Snapshot(record: true) and Stream's snapshot_every both end here, so the
// run file (and its XDMF description) holds the same thing either way.
void Processor::record_snapshot(SnapshotColumns&& columns) {
    last_recorded_snapshot_ = columns.step;
    out_.snapshot(std::move(columns));
}

std::optional<v1::Error> Processor::snapshot(const v1::SnapshotRequest& r, v1::Reply& reply) {
    // Recorded snapshots are spaced so that they add at most ~700 bytes of
    // run file a step (validate.h).
    const long spacing = recorded_snapshot_spacing(world_->grains().size());
    const long step = world_->step_count();
    if (r.record() && last_recorded_snapshot_ >= 0 && step >= last_recorded_snapshot_ &&
        step - last_recorded_snapshot_ < spacing)
        return make_error("state", "snapshot.record", "true",
                          "one recorded snapshot per " + std::to_string(spacing) +
                              " steps (the last at step " + std::to_string(last_recorded_snapshot_) +
                              "; the next from step " +
                              std::to_string(last_recorded_snapshot_ + spacing) +
                              "), or record: false");
    // Nor too close before the next one snapshot_every records: the bound
    // holds for both kinds together, and the cadence stays regular.
    const long every = stream_.snapshot_every;
    const long next_due = every > 0 ? (step / every + 1) * every : 0;
    if (r.record() && every > 0 && next_due - step < spacing)
        return make_error("state", "snapshot.record", "true",
                          "one recorded snapshot per " + std::to_string(spacing) +
                              " steps (snapshot_every records the next at step " +
                              std::to_string(next_due) + "), or record: false");
    SnapshotColumns columns = snapshot_columns();
    v1::SnapshotReply* s = reply.mutable_snapshot();
    *s->mutable_id() = {columns.id.begin(), columns.id.end()};
    *s->mutable_kind() = {columns.kind.begin(), columns.kind.end()};
    auto copy = [&](const char* name, google::protobuf::RepeatedField<double>* out) {
        const auto& c = columns.columns[name];
        *out = {c.begin(), c.end()};
    };
    copy("x", s->mutable_x());
    copy("z", s->mutable_z());
    copy("vx", s->mutable_vx());
    copy("vz", s->mutable_vz());
    copy("theta", s->mutable_theta());
    copy("omega", s->mutable_omega());
    copy("radius", s->mutable_radius());
    s->set_box_length(world_->box_length());
    *s->mutable_contact_i() = {columns.contact_i.begin(), columns.contact_i.end()};
    *s->mutable_contact_j() = {columns.contact_j.begin(), columns.contact_j.end()};
    *s->mutable_contact_normal_force() = {columns.contact_normal.begin(),
                                          columns.contact_normal.end()};
    *s->mutable_contact_tangential_force() = {columns.contact_tangential.begin(),
                                              columns.contact_tangential.end()};
    if (r.record()) record_snapshot(std::move(columns));
    return std::nullopt;
}

std::optional<v1::Error> Processor::stream(const v1::StreamRequest& r, v1::Reply& reply) {
    if (auto e = validate_stream(r, world_->grains().size())) return e;
    // Profiles no more often than every `bins` steps: 48 bytes a bin a row.
    const long profile_every = r.profile_every() != 0 ? r.profile_every() : stream_.profile_every;
    const int bins = r.profile_bins() > 0 ? r.profile_bins() : stream_.profile_bins;
    if (profile_every > 0 && profile_every < bins)
        return make_error("invalid_value", "stream.profile_every", std::to_string(profile_every),
                          "at least profile_bins (" + std::to_string(bins) +
                              ") steps, or -1 (never): a profile row is 48 bytes a bin");
    if (r.every() > 0) stream_.every = r.every();
    if (r.record_every() > 0) stream_.record_every = r.record_every();
    if (r.profile_every() != 0) stream_.profile_every = r.profile_every();
    if (r.profile_bins() > 0) stream_.profile_bins = r.profile_bins();
    if (r.fields_size() > 0) set_frame_fields(r.fields(), stream_);
    if (r.slip_velocity() > 0) watch_.set_slip_velocity(r.slip_velocity());
    if (r.has_snapshot_every()) stream_.snapshot_every = r.snapshot_every();
    v1::StreamReply* s = reply.mutable_stream();
    s->set_every(stream_.every);
    s->set_record_every(stream_.record_every);
    s->set_profile_every(stream_.profile_every);
    s->set_profile_bins(stream_.profile_bins);
    for (const std::string& name : frame_fields(stream_)) s->add_fields(name);
    s->set_slip_velocity(watch_.slip_velocity());
    s->set_snapshot_every(stream_.snapshot_every);
    return std::nullopt;
}

void Processor::advance() {
    world_->set_loads(schedule_.at(world_->step_count()));
    world_->step();
    // Between steps the world shows the loads of the coming step, so a Query
    // reports what is in force now.
    world_->set_loads(schedule_.at(world_->step_count()));
    after_step();
}

// A step the world cannot take ends the run with an error event; the server
// goes on. An explicit fluid step beyond its stability limit is caught before
// anything moves (check_fluid_step); any other failure inside World::step
// (e.g. a matrix that cannot be factorised) is caught after it, and the event
// says that the state may be part-way through that step.
void Processor::step() {
    if (const auto refusal = check_fluid_step(*world_)) {
        emit("error", *refusal);
        finish_run("error");
        return;
    }
    try {
        advance();
    } catch (const std::exception& e) {
        emit("error", std::string(e.what()) + " (the state may be part-way through step " +
                          std::to_string(world_->step_count()) + "; restore a checkpoint)");
        finish_run("error");
        return;
    }
    ++run_.done;
    const MotionSample sample{world_->step_count(), world_->time(), world_->top_wall().vx, 0,
                              world_->top_wall().z - world_->reference_z()};
    for (std::size_t k = 0; k < run_.until.size(); ++k)
        if (run_.until[k].update(sample)) {
            finish_run("condition:" + run_.until[k].name());
            return;
        }
    if (run_.done >= run_.max_steps) finish_run(run_.bound_reason);
}

// Outputs due at this step, and the motion events.
void Processor::after_step() {
    const long step = world_->step_count();
    const TopWall& wall = world_->top_wall();
    std::vector<MotionEvent> events;
    watch_.update({step, world_->time(), wall.vx, wall.x - world_->reference_x(),
                   wall.z - world_->reference_z()},
                  events);
    for (const MotionEvent& e : events) emit(e.kind, e.detail, e.value);

    const bool frame_due = step % stream_.every == 0;
    const bool record_due = step % stream_.record_every == 0;
    const bool profiles_due = stream_.profile_every > 0 && step % stream_.profile_every == 0;
    // Snapshot(record: true) keeps clear of these (Processor::snapshot), so
    // the cadence never waits for it.
    if (stream_.snapshot_every > 0 && step % stream_.snapshot_every == 0)
        record_snapshot(snapshot_columns());
    if (!frame_due && !record_due && !profiles_due) return;
    // The run file's rows carry the coordination; a frame only if asked.
    const Observables o = observe(*world_, record_due || (frame_due && stream_.frame_contacts)
                                               ? ContactCount::measured
                                               : ContactCount::skipped);
    std::optional<DepthProfiles> profiles;
    if (profiles_due || (frame_due && stream_.frame_profiles))
        profiles = depth_profiles(*world_, stream_.profile_bins);
    if (record_due) {
        // Once per flush, the whole state's hash at this row's step.
        if (out_.wants_state_hash()) out_.state_hash({step, o.time, world_->state_hash()});
        out_.series(o);
        ++series_rows_;
    }
    if (profiles_due) out_.profiles(step, o.time, *profiles);
    if (frame_due) {
        v1::Frame frame;
        to_proto(o, frame.mutable_observables());
        if (!stream_.frame_contacts) {  // the same frames whether or not a row was due
            v1::Observables* f = frame.mutable_observables();
            f->set_coordination(std::nan(""));
            f->set_coordination_no_rattlers(std::nan(""));
            f->set_rattler_fraction(std::nan(""));
        }
        if (stream_.frame_profiles) to_proto(*profiles, frame.mutable_profiles());
        out_.frame(std::move(frame));
    }
}

void Processor::finish_run(const std::string& reason) {
    last_finished_ = run_.id;
    last_reason_ = reason;
    last_end_step_ = world_->step_count();
    run_.active = false;
    run_.until.clear();
    continuation_open_ = run_.continued && reason == run_.bound_reason;
    if (!continuation_open_) emit("run_finished", reason);
}

void Processor::end_run(const std::string& reason) {
    if (run_.active) {
        run_.continued = false;
        finish_run(reason);
    } else if (continuation_open_) {
        continuation_open_ = false;
        emit("run_finished", reason);
    }
}

void Processor::emit(const std::string& kind, const std::string& detail, double value) {
    v1::Event e;
    e.set_step(world_->step_count());
    e.set_time(world_->time());
    e.set_kind(kind);
    e.set_detail(detail);
    e.set_value(value);
    e.set_run_id(run_.id);
    to_proto(world_->loads(), e.mutable_loads());
    out_.event(std::move(e));
}

}  // namespace gouge::service
