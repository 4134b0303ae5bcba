#pragma once
// The recorder: a thread that owns the run file. The simulation thread only
// appends to in-memory buffers; every flush period the recorder writes them
// all and calls H5Fflush right away, so the file is consistent on disk except
// during that short burst — a server killed with SIGKILL leaves a file that
// opens, holding everything up to the last flush.
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "io/run_file.h"

namespace gouge::service {

class Recorder {
  public:
    Recorder(std::unique_ptr<RunFile> file, std::chrono::milliseconds flush_period);
    ~Recorder();
    Recorder(const Recorder&) = delete;
    Recorder& operator=(const Recorder&) = delete;

    void series(const Observables& o);
    void profiles(long step, double time, const DepthProfiles& p);
    void snapshot(SnapshotColumns&& s);
    void journal(JournalRow&& row);
    void event(EventRow&& row);
    // Writes everything buffered, flushes and closes the file.
    void stop();
    std::uint64_t rows_dropped() const;

  private:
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
    };
    void loop();
    void write(Buffers& b);

    std::unique_ptr<RunFile> file_;
    std::chrono::milliseconds period_;
    mutable std::mutex mutex_;
    std::condition_variable wake_;
    Buffers pending_;
    bool stopping_ = false;
    std::uint64_t dropped_ = 0;
    std::thread thread_;
};

}  // namespace gouge::service
