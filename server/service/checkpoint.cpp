// Checkpoints: the World's whole state (io/state_file.h) plus what the service
// keeps beside it — the load schedule (ramps in progress) and the stream
// settings — so that a restored server continues bit for bit.
#include "io/state_file.h"
#include "service/processor.h"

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
    return m;
}
}  // namespace

void Processor::save_checkpoint(const std::string& path) const {
    save_state(path, *world_,
               {{"service.load_schedule", schedule_.serialize()},
                {"service.stream",
                 settings_message(stream_, watch_.slip_velocity()).SerializeAsString()},
                {"service.stream_fields", "complete"}});
}

void Processor::restore_checkpoint(const std::string& path, const std::string& shown) {
    // Everything is read and checked before anything is replaced.
    LoadedState loaded = load_state(path);
    std::optional<LoadSchedule> schedule;
    if (auto it = loaded.extra.find("service.load_schedule"); it != loaded.extra.end())
        schedule = LoadSchedule::deserialize(it->second);
    std::optional<v1::StreamRequest> settings;
    if (auto it = loaded.extra.find("service.stream"); it != loaded.extra.end()) {
        settings.emplace();
        if (!settings->ParseFromString(it->second))
            throw std::runtime_error("state file " + path + ": corrupt stream settings");
    }
    auto world = std::make_unique<World>(loaded.scene, std::move(loaded.state));
    // The thread count is the server's (how it runs, not what it computes:
    // checkpoints do not hold it), so Info's count and its source stay true.
    world->set_threads(world_->threads());
    end_run("restored");  // the restored state is not the run's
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
    }
    paused_ = false;
    emit("restored", shown.empty() ? path : shown);
}

}  // namespace gouge::service
