#pragma once
// The run file: one HDF5 file per server run holding what happened, for
// analysis after the fact (layout: docs/run-file.md). Time series, depth
// profiles, the command journal and events are extendable chunked datasets
// that grow by appending; snapshots are groups written on request, each
// also described in an XDMF file beside the run file (io/xdmf.h). Every
// dataset carries its unit (io/dataset_units.h).
//
// Not thread-safe: one thread owns a RunFile (the service's recorder). The
// caller decides when to flush(); after a flush a killed process leaves a file
// that opens with everything written up to that flush.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/observe.h"
#include "core/units.h"

namespace gouge {

struct RunFileHeader {
    std::string scene_name;
    std::string scene_json;  // nondimensional (scene_to_json)
    Units units;
    double dt = 0;  // [t0]
    std::string gouge_version;
    int protocol_version = 0;
    bool wet = false;
    // The earlier run file found at this path and kept under this name
    // (io/run_file_keep.h); "" if there was none. Written as an attribute.
    std::string kept_run_file;
};

struct JournalRow {
    long step = 0;    // step at which the command took effect
    double time = 0;  // [t0]
    std::uint64_t request_id = 0;
    std::string command;  // e.g. "set_load"
    std::string request;  // the whole request as JSON (protobuf JSON mapping)
    std::string client;   // who sent it: the CURVE key's name, "" without keys
    // Series rows recorded before this command: the journal's place among
    // them, which steps alone cannot give once a restore goes back in time.
    // -1: not known (files from before this column).
    long series_rows = -1;
    // Checkpoint and restore: World::state_hash of the state saved or
    // brought; a replay refuses a checkpoint that changed since. 0 otherwise.
    std::uint64_t state_hash = 0;
};

// World::state_hash at a step, recorded once per flush: a replay checks the
// whole state there, not only the series columns.
struct HashRow {
    long step = 0;
    double time = 0;  // [t0]
    std::uint64_t state_hash = 0;
};

struct EventRow {
    long step = 0;
    double time = 0;
    std::string kind;
    std::string detail;
    double value = 0;
};

struct SnapshotColumns {
    long step = 0;
    double time = 0;
    std::vector<std::int32_t> id, kind;
    std::map<std::string, std::vector<double>> columns;  // x, z, vx, ... [d̄, d̄/t0, rad]
    // Touching pairs (grain ids = positions above) and their forces [E·d̄²].
    std::vector<std::int32_t> contact_i, contact_j;
    std::vector<double> contact_normal, contact_tangential;
    // Pore-pressure grid of a wet scene (nz rows of nx nodes, row 0 at z0) [E, d̄].
    int pressure_nx = 0, pressure_nz = 0;
    double pressure_dx = 0, pressure_dz = 0, pressure_z0 = 0;
    std::vector<double> pressure;
};

class RunFile {
  public:
    enum class Existing { refuse, overwrite };
    // Creates `path` and writes the header attributes. An existing file is
    // refused (the caller keeps it first: io/run_file_keep.h) unless
    // `existing` is overwrite. Throws std::runtime_error naming the path.
    RunFile(const std::string& path, const RunFileHeader& header,
            Existing existing = Existing::refuse);
    ~RunFile();
    RunFile(const RunFile&) = delete;
    RunFile& operator=(const RunFile&) = delete;

    void append_series(const std::vector<Observables>& rows);
    void append_profiles(long step, double time, const DepthProfiles& profiles);
    void write_snapshot(const SnapshotColumns& snapshot);
    void append_journal(const std::vector<JournalRow>& rows);
    void append_events(const std::vector<EventRow>& rows);
    void append_hashes(const std::vector<HashRow>& rows);
    void flush();
    void close();
    // Reserves `bytes` of disk beyond the file's end (fallocate, size kept),
    // so that writes of up to that much cannot fail for want of space. A
    // flush that fails part-way may already have rewritten HDF5 metadata in
    // place (the superblock's end address, dataset extents), and the file
    // would no longer open; reserving first is what keeps a full disk from
    // damaging it. `unsupported`: the file system cannot reserve.
    enum class Reserve { reserved, no_space, unsupported };
    Reserve reserve(std::uint64_t bytes);
    // After a failed write: nothing more reaches the file (whatever HDF5
    // still holds is flushed into /dev/null when it closes). Never throws;
    // the RunFile is closed after it.
    void abandon();
    bool abandoned() const { return abandoned_; }
    // The file's length at the last successful flush() [bytes].
    std::uint64_t flushed_bytes() const { return flushed_bytes_; }
    const std::string& path() const { return path_; }

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    std::string path_;
    std::uint64_t flushed_bytes_ = 0;
    bool abandoned_ = false;
};

// Reads the journal back (replay, tests). Throws std::runtime_error.
std::vector<JournalRow> read_journal(const std::string& path);

// Reads /hashes back (empty for files from before it). Throws std::runtime_error.
std::vector<HashRow> read_hashes(const std::string& path);

// Reads the series back: step and the recorded Observables columns; other
// members stay 0. Each reader returns only the rows the writer's last
// completed flush counted (a killed writer may leave longer or unequal
// columns behind them). Throws std::runtime_error.
std::vector<Observables> read_series(const std::string& path);

// The recorded series columns, by name, for comparing Observables.
std::vector<std::pair<std::string, double Observables::*>> series_columns();

}  // namespace gouge
