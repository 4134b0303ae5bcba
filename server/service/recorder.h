#pragma once
// The recorder: a thread that owns the run file. The simulation thread only
// appends to in-memory buffers; every flush period the recorder writes them
// all and calls H5Fflush right away, so the file is consistent on disk except
// during that short burst — a server killed with SIGKILL leaves a file that
// opens, holding everything up to the last flush.
//
// A full disk stops the recording, never the server: before each burst the
// recorder reserves the disk space it may take (RunFile::reserve, with the
// estimate of run_file_space.h). No room, and nothing of the burst is
// written: the file stays as the last flush left it, consistent, and is
// closed. A write that fails anyway abandons the file (RunFile::abandon).
// Either way the recorder stops for good, tells `on_stop` once, and drops
// what it is given from then on (counted).
#include <atomic>
#include <chrono>
#include <functional>
#include <string>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "io/run_file.h"

namespace gouge::service {

class Recorder {
  public:
    // on_stop(step, time, why): called once, on the recorder's thread, when
    // recording stops before stop() (the server publishes an error event).
    using StopNotice = std::function<void(long step, double time, const std::string& why)>;
    Recorder(std::unique_ptr<RunFile> file, std::chrono::milliseconds flush_period,
             StopNotice on_stop = {});
    ~Recorder();
    Recorder(const Recorder&) = delete;
    Recorder& operator=(const Recorder&) = delete;

    void series(const Observables& o);
    void profiles(long step, double time, const DepthProfiles& p);
    void snapshot(SnapshotColumns&& s);
    void journal(JournalRow&& row);
    void event(EventRow&& row);
    // One state hash per flush: wanted again once a flush has been written.
    bool wants_state_hash() const { return hash_wanted_.load(std::memory_order_relaxed); }
    void state_hash(const HashRow& row);
    // Writes everything buffered, flushes and closes the file.
    void stop();
    std::uint64_t rows_dropped() const;
    // Whether recording stopped early, and why ("" while it records).
    bool stopped_early() const;
    std::string stop_reason() const;

    // What one flush writes (public for the size estimate, run_file_space.h).
    struct ProfileRow {
        long step;
        double time;
        DepthProfiles profiles;
    };
    struct Buffers {
        std::vector<Observables> series;
        std::vector<ProfileRow> profiles;
        std::vector<SnapshotColumns> snapshots;
        std::vector<JournalRow> journal;
        std::vector<EventRow> events;
        std::vector<HashRow> hashes;
    };

  private:
    void loop();
    void write(Buffers& b);
    void stop_recording(const Buffers& b, const std::string& why);

    std::unique_ptr<RunFile> file_;
    std::chrono::milliseconds period_;
    mutable std::mutex mutex_;
    std::condition_variable wake_;
    Buffers pending_;
    bool stopping_ = false;
    bool stopped_early_ = false;  // a full disk: nothing more is written
    std::string stop_reason_;
    std::uint64_t dropped_ = 0;
    StopNotice on_stop_;
    std::atomic<bool> hash_wanted_{true};
    std::thread thread_;
};

}  // namespace gouge::service
