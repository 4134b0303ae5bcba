#pragma once
// Checks of command arguments against what the running world allows. Pure
// functions: a refused command changes nothing. Each error names the field,
// the value received and what is allowed.
#include <optional>

#include "core/scene/scene.h"
#include "core/grains/walls.h"
#include "gouge.pb.h"

namespace gouge::service {

struct ValidationContext {
    Loads target;                // loads after any ramp in progress [E]
    const Scene* scene = nullptr;  // the running scene (its load rules: core/load_check.h)
    double dt = 0;               // [t0]
};

std::optional<v1::Error> validate_set_load(const v1::SetLoadRequest& r, const ValidationContext& c);
std::optional<v1::Error> validate_run(const v1::RunRequest& r, const ValidationContext& c);
std::optional<v1::Error> validate_query(const v1::QueryRequest& r);
// `grains`: the running world's, which sets the spacing of recorded snapshots.
std::optional<v1::Error> validate_stream(const v1::StreamRequest& r, long grains);
std::optional<v1::Error> validate_path(const std::string& field, const std::string& path);

// Upper bound on a run's length and on cadences [steps].
constexpr long kMaxSteps = 1L << 40;
constexpr int kMaxProfileBins = 10000;  // Query's profiles (not recorded)
// The longest a Query waits for a run's end (query.after_run) before it is
// answered as it stands; a client waiting longer asks again.
constexpr std::uint32_t kMaxQueryWaitMs = 60000;
// What a client may make the run file record, and what that costs at most:
// series 208 B / 5 steps, profiles 48 B a bin / (bins steps), a snapshot of
// N grains (~170 N bytes) per max(100, N / 4) steps: under 800 bytes a step.
constexpr int kMaxConditions = 16;  // until conditions per run
constexpr long kMinRecordEvery = 5;
constexpr long kMinProfileEvery = 10;
constexpr int kMaxRecordedProfileBins = 1000;
constexpr long kMinRecordedSnapshotSpacing = 100;

// The fewest steps between recorded snapshots of `grains` grains, whether
// asked one by one (Snapshot record: true) or by Stream's snapshot_every.
inline long recorded_snapshot_spacing(long grains) {
    return grains / 4 > kMinRecordedSnapshotSpacing ? grains / 4 : kMinRecordedSnapshotSpacing;
}

}  // namespace gouge::service
