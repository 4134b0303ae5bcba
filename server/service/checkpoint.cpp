// Checkpoints: the World's whole state (io/state_file.h) plus what the service
// keeps beside it — the load schedule (ramps in progress) and the stream
// settings — so that a restored server continues bit for bit.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "io/atomic_file.h"
#include "io/state_file.h"
#include "service/processor.h"
#include "service/protocol.h"

namespace gouge::service {

namespace {
v1::StreamRequest settings_message(const StreamSettings& s, double slip_velocity) {
    v1::StreamRequest m;
    m.set_every(s.every);
    m.set_record_every(s.record_every);
    m.set_profile_every(s.profile_every);
    m.set_profile_bins(s.profile_bins);
    for (const std::string& name : frame_fields(s)) m.add_fields(name);
    m.set_slip_velocity(slip_velocity);
    m.set_snapshot_every(s.snapshot_every);
    return m;
}
}  // namespace

std::map<std::string, std::string> Processor::checkpoint_extra() const {
    return {{"service.load_schedule", schedule_.serialize()},
            {"service.stream", settings_message(stream_, watch_.slip_velocity()).SerializeAsString()},
            {"service.stream_fields", "complete"}};
}

void Processor::save_checkpoint(const std::string& path) const {
    save_state(path, *world_, checkpoint_extra());
}

void Processor::save_checkpoint(const DataDir::WriteTarget& target, const std::string& shown) const {
    write_file_atomically(target.folder.get(), target.name, encode_state(*world_, checkpoint_extra()),
                          shown);
}

namespace {
// The drag's law and factor, when not the defaults.
std::string grain_drag_form(const FluidSpec& f) {
    std::string form;
    form += " (" + f.grain_drag_law + ")";
    if (f.grain_drag_factor != 1.0) form += " times " + number_text(f.grain_drag_factor);
    return form;
}

// The model, and for the coupled one its coupling and grid: a cell grid's
// rows are not a wall-row grid's, though their count may agree.
std::string fluid_model_of(const Scene& s) {
    if (!s.fluid) return "none (dry)";
    if (s.fluid->model != "coupled") return s.fluid->model;
    return "coupled (" + s.fluid->coupling + " coupling on " + (s.fluid->grid == "cells" ? "cells" : "wall rows") +
           (s.fluid->grain_drag ? ", with the grains' drag" + grain_drag_form(*s.fluid) : "") + ")";
}

// A server's run file and Info describe one scene: a checkpoint of another
// scene, or of the same scene under another fluid model, would continue a
// different experiment under this one's name.
void check_same_experiment(const Scene& running, const Scene& saved, const std::string& shown) {
    if (saved.name != running.name)
        throw std::runtime_error("state file " + shown + " holds scene '" + saved.name +
                                 "'; this server runs scene '" + running.name +
                                 "' and restores only its checkpoints (start a server with "
                                 "--restore for another scene)");
    if (fluid_model_of(saved) != fluid_model_of(running))
        throw std::runtime_error("state file " + shown + " holds scene '" + saved.name +
                                 "' with fluid model " + fluid_model_of(saved) +
                                 "; this server runs it with fluid model " +
                                 fluid_model_of(running));
}
}  // namespace

void Processor::restore_checkpoint(const std::string& path, const std::string& shown) {
    const std::string named = shown.empty() ? path : shown;
    UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
    if (!fd)
        throw std::runtime_error("state file " + named + ": cannot be opened (" +
                                 std::strerror(errno) + ")");
    restore_checkpoint(fd.get(), named);
}

void Processor::restore_checkpoint(int fd, const std::string& named) {
    // Everything is read and checked before anything is replaced. Messages
    // name the file as the client named it, not where it lives.
    LoadedState loaded = load_state(fd, named);
    check_same_experiment(world_->scene(), loaded.scene, named);
    std::optional<LoadSchedule> schedule;
    if (auto it = loaded.extra.find("service.load_schedule"); it != loaded.extra.end())
        try {
            schedule = LoadSchedule::deserialize(it->second);
        } catch (const std::exception& e) {
            throw std::runtime_error("state file " + named + ": " + e.what());
        }
    std::optional<v1::StreamRequest> settings;
    if (auto it = loaded.extra.find("service.stream"); it != loaded.extra.end()) {
        settings.emplace();
        if (!settings->ParseFromString(it->second))
            throw std::runtime_error("state file " + named + ": corrupt stream settings");
        // The bounds a Stream command has (a file is no more trusted than a client).
        if (auto e = validate_stream(*settings, static_cast<long>(loaded.state.grains.size())))
            throw std::runtime_error("state file " + named + ": stream settings: " + e->message());
    }
    auto world = std::make_unique<World>(loaded.scene, std::move(loaded.state));
    // The thread count is the server's (how it runs, not what it computes:
    // checkpoints do not hold it), so Info's count and its source stay true.
    world->set_threads(world_->threads());
    end_run("restored");  // the restored state is not the run's
    last_recorded_snapshot_ = -1;  // the step count starts again from the file's
    world_ = std::move(world);
    schedule_ = schedule ? *schedule : LoadSchedule(world_->loads());
    watch_ = MotionWatch(world_->dt(), thresholds_);
    if (settings) {
        stream_.every = std::max<long>(1, settings->every());
        stream_.record_every = std::max<long>(1, settings->record_every());
        stream_.profile_every = settings->profile_every();
        stream_.profile_bins = std::max(1, settings->profile_bins());
        set_frame_fields(settings->fields(), stream_);
        // A checkpoint from before frames could leave the coordination out
        // lists no "contacts" but had it in every frame; later ones say so.
        if (!loaded.extra.count("service.stream_fields")) stream_.frame_contacts = true;
        if (settings->slip_velocity() > 0) watch_.set_slip_velocity(settings->slip_velocity());
        // Checkpoints from before the setting recorded no snapshots on a cadence.
        stream_.snapshot_every = settings->has_snapshot_every() ? settings->snapshot_every() : 0;
    }
    paused_ = false;
    emit("restored", named);
}

}  // namespace gouge::service
