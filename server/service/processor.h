#pragma once
// The command processor: owns the World between steps, executes commands at
// step boundaries and advances runs. Single-threaded and socket-free, so the
// same code serves the server's simulation thread, tests and journal replay.
#include <algorithm>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/world.h"
#include "gouge.pb.h"
#include "service/conditions.h"
#include "service/data_dir.h"
#include "service/load_schedule.h"
#include "service/outputs.h"
#include "service/query_board.h"
#include "service/validate.h"

namespace gouge::service {

struct ServiceInfo {
    std::string pub_endpoint;  // reported by Info
    std::string run_file;      // reported by Info ("" if none)
    DataDir data_dir;          // where Checkpoint and Restore names live
    std::string run_file_previous;  // Info: what became of an earlier file there
    std::string threads_source;  // why the step has its thread count, reported by Info
};

// Diagnostics and recording cadence (StreamRequest in gouge.proto).
struct StreamSettings {
    long every = 100;         // PUB frame every this many steps
    long record_every = 100;  // run-file series row every this many steps
    long profile_every = -1;  // run-file depth profiles; -1 = never
    int profile_bins = 20;
    long snapshot_every = 0;  // recorded snapshots; 0 = never
    bool frame_profiles = false;
    bool frame_contacts = true;  // coordination in frames ("contacts" field)
};

// Takes the frame parts from a StreamRequest.fields list (the whole set).
inline void set_frame_fields(const google::protobuf::RepeatedPtrField<std::string>& fields, StreamSettings& s) {
    auto listed = [&](const char* name) { return std::find(fields.begin(), fields.end(), name) != fields.end(); };
    s.frame_profiles = listed("profiles");
    s.frame_contacts = listed("contacts");
}

// The frame parts in force, as StreamRequest.fields names them.
inline std::vector<std::string> frame_fields(const StreamSettings& s) {
    std::vector<std::string> names{"observables"};
    if (s.frame_contacts) names.push_back("contacts");
    if (s.frame_profiles) names.push_back("profiles");
    return names;
}

class Processor {
  public:
    Processor(World world, Outputs& outputs, ServiceInfo info = {});

    // Executes one command at the current step boundary. A refused command
    // changes nothing; an accepted one is journaled, except the pure reads
    // Info and Query.
    // `client` names who sent it (the key's name under CURVE) for the journal.
    v1::Reply handle(const v1::Request& request, const std::string& client = "");

    // True while a run is in progress and not paused: the caller should step().
    bool wants_to_step() const { return run_.active && !paused_; }
    // The id of the last run that finished (0: none), as RunStatus says it.
    std::uint64_t last_finished() const { return last_finished_; }
    // One step of the current run, then its stop conditions and outputs.
    void step();
    // One step outside any run (journal replay): loads, physics, outputs.
    void advance();

    bool shutdown_requested() const { return shutdown_; }
    // What the Queries of `wants` are answered from (service/query_board.h):
    // the same fields as Query's reply, at this step boundary.
    QueryView query_view(const QueryWants& wants) const;
    const World& world() const { return *world_; }
    const LoadSchedule& schedule() const { return schedule_; }
    const StreamSettings& stream_settings() const { return stream_; }

    // Checkpoint I/O on real paths, also used by the server at start
    // (--restore, the operator's path); client names go through DataDir.
    void save_checkpoint(const std::string& path) const;
    // Throws; state untouched on failure. `shown` names the file in the
    // "restored" event and in errors (default: the path).
    void restore_checkpoint(const std::string& path, const std::string& shown = "");
    // The same on a file DataDir opened (read once, by descriptor).
    void restore_checkpoint(int fd, const std::string& shown);
    // Into a folder DataDir opened, through a random O_EXCL temporary.
    void save_checkpoint(const DataDir::WriteTarget& target, const std::string& shown) const;

  private:
    std::map<std::string, std::string> checkpoint_extra() const;
    // The step of the last recorded snapshot (-1: none since start or restore).
    long last_recorded_snapshot_ = -1;
    long series_rows_ = 0;  // series rows sent to the run file so far
    struct Run {
        bool active = false;
        std::uint64_t id = 0;
        long start_step = 0, max_steps = 0, done = 0;
        std::vector<StopCondition> until;
        std::string bound_reason;  // why the run ends at max_steps
        bool continued = false;    // the client will go on with another Run
    };

    v1::Reply ok_reply(const v1::Request& request) const;
    std::optional<v1::Error> execute(const v1::Request& request, v1::Reply& reply);
    ValidationContext validation_context() const;
    std::optional<v1::Error> set_load(const v1::SetLoadRequest& r, v1::Reply& reply);
    std::optional<v1::Error> start_run(const v1::RunRequest& r, v1::Reply& reply);
    void query(const v1::QueryRequest& r, v1::QueryReply* q) const;
    // The fluid model's pressure field, if it keeps one on a grid.
    std::optional<PressureField> pressure_field() const;
    bool pressure_grid(v1::PressureGrid* grid) const;  // false: no field to give
    std::optional<v1::Error> snapshot(const v1::SnapshotRequest& r, v1::Reply& reply);
    SnapshotColumns snapshot_columns() const;
    void record_snapshot(SnapshotColumns&& columns);
    std::optional<v1::Error> stream(const v1::StreamRequest& r, v1::Reply& reply);
    void info(v1::Reply& reply) const;
    void fill_status(v1::RunStatus* status) const;
    void finish_run(const std::string& reason);
    void after_step();
    // Ends the current run, or closes a continued one waiting for its next
    // chunk, with a run_finished event either way.
    void end_run(const std::string& reason);
    void emit(const std::string& kind, const std::string& detail, double value = 0);
    void journal(const v1::Request& request);

    std::unique_ptr<World> world_;
    Outputs& out_;
    ServiceInfo info_;
    LoadSchedule schedule_;
    StreamSettings stream_;
    MotionThresholds thresholds_;
    MotionWatch watch_;
    Run run_;
    std::uint64_t next_run_id_ = 1;
    std::uint64_t last_finished_ = 0;
    std::string last_reason_;
    long last_end_step_ = 0;
    // A continued run ended by its bound: the next Run is its continuation
    // (no run_started event). Restore and shutdown close it.
    bool continuation_open_ = false;
    bool paused_ = false;
    bool shutdown_ = false;
};

}  // namespace gouge::service
