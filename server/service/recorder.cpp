#include "service/recorder.h"

#include <algorithm>

#include "service/run_file_space.h"

#include <iostream>

namespace gouge::service {

namespace {
BurstSize size_of(const Recorder::Buffers& b) {
    BurstSize size;
    size.series_rows = b.series.size();
    size.profile_rows = b.profiles.size();
    for (const auto& p : b.profiles)
        size.profile_bins = std::max<std::uint64_t>(size.profile_bins, p.profiles.z.size());
    for (const SnapshotColumns& s : b.snapshots) {
        std::uint64_t bytes = 8 * (s.id.size() + s.kind.size() + s.contact_i.size() + s.contact_j.size()) +
                              8 * (s.contact_normal.size() + s.contact_tangential.size() + s.pressure.size());
        for (const auto& [name, column] : s.columns) bytes += 8 * column.size();
        size.snapshot_bytes += bytes + 16 * 1024;  // and the group's metadata, the XDMF
    }
    for (const JournalRow& r : b.journal) size.text_bytes += 64 + r.command.size() + r.request.size() + r.client.size();
    for (const EventRow& e : b.events) size.text_bytes += 64 + e.kind.size() + e.detail.size();
    return size;
}

// Series rows kept in memory between flushes; beyond this they are dropped
// (counted) rather than let memory grow without bound.
constexpr std::size_t kMaxBufferedRows = 1 << 20;
}  // namespace

Recorder::Recorder(std::unique_ptr<RunFile> file, std::chrono::milliseconds flush_period,
                   StopNotice on_stop)
    : file_(std::move(file)), period_(flush_period), on_stop_(std::move(on_stop)) {
    thread_ = std::thread([this] { loop(); });
}

Recorder::~Recorder() { stop(); }

void Recorder::series(const Observables& o) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopped_early_ || pending_.series.size() >= kMaxBufferedRows) {
        ++dropped_;
        return;
    }
    pending_.series.push_back(o);
}

void Recorder::profiles(long step, double time, const DepthProfiles& p) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopped_early_ || pending_.profiles.size() >= kMaxBufferedRows) {
        ++dropped_;
        return;
    }
    pending_.profiles.push_back({step, time, p});
}

void Recorder::snapshot(SnapshotColumns&& s) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopped_early_) {
        ++dropped_;
        return;
    }
    pending_.snapshots.push_back(std::move(s));
}

void Recorder::journal(JournalRow&& row) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopped_early_) {
        ++dropped_;
        return;
    }
    pending_.journal.push_back(std::move(row));
}

void Recorder::event(EventRow&& row) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopped_early_) {
        ++dropped_;
        return;
    }
    pending_.events.push_back(std::move(row));
}

void Recorder::state_hash(const HashRow& row) {
    std::lock_guard<std::mutex> lock(mutex_);
    hash_wanted_.store(false, std::memory_order_relaxed);
    if (stopped_early_) return;
    pending_.hashes.push_back(row);
}

std::uint64_t Recorder::rows_dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
}

bool Recorder::stopped_early() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return stopped_early_;
}

std::string Recorder::stop_reason() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return stop_reason_;
}

void Recorder::stop() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stopping_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable()) thread_.join();
}

void Recorder::loop() {
    // Flushes start on a fixed beat, not a period after the last one ended,
    // so the time a burst takes to write does not stretch the interval (and
    // a SIGKILL loses at most one period plus one burst).
    auto next = std::chrono::steady_clock::now() + period_;
    for (;;) {
        Buffers batch;
        bool last;
        {
            std::unique_lock<std::mutex> lock(mutex_);
            wake_.wait_until(lock, next, [&] { return stopping_; });
            next = std::max(next + period_, std::chrono::steady_clock::now());
            std::swap(batch, pending_);
            last = stopping_;
        }
        bool stopped;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            stopped = stopped_early_;
        }
        if (!stopped) {
            // Room for the burst is reserved before any of it is written;
            // where the file system cannot reserve, free space is compared.
            const std::uint64_t needed = burst_bytes(size_of(batch)) + kDiskMargin;
            const RunFile::Reserve reserved = file_->reserve(needed);
            const std::uint64_t free = reserved == RunFile::Reserve::unsupported
                                           ? free_bytes(file_->path())
                                           : reserved == RunFile::Reserve::reserved ? needed : 0;
            if (free < needed) {
                // Nothing of this burst is written: the file stays as the
                // last flush left it, and closes cleanly.
                stop_recording(batch, "the disk holding " + file_->path() +
                                          " has no room for the next flush (up to " +
                                          std::to_string(needed) + " bytes)");
                try {
                    file_->close();
                } catch (const std::exception&) {
                    file_->abandon();
                }
            } else {
                try {
                    write(batch);
                    if (last) file_->close();
                } catch (const std::exception& e) {
                    // A write failed part-way: back to the last good flush.
                    file_->abandon();
                    stop_recording(batch, e.what());
                }
            }
        }
        if (last) return;
    }
}

void Recorder::stop_recording(const Buffers& b, const std::string& why) {
    long step = 0;
    double time = 0;
    if (!b.series.empty()) step = b.series.back().step, time = b.series.back().time;
    if (!b.journal.empty() && b.journal.back().step >= step)
        step = b.journal.back().step, time = b.journal.back().time;
    const std::string detail = "run file: recording stopped, the file holds everything up to "
                               "its last flush (" + std::to_string(file_->flushed_bytes()) +
                               " bytes); the run goes on unrecorded: " + why;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stopped_early_ = true;
        stop_reason_ = detail;
        dropped_ += b.series.size() + b.profiles.size() + b.snapshots.size() + b.journal.size() +
                    b.events.size();
        // What came in since the batch was taken is dropped too.
        dropped_ += pending_.series.size() + pending_.profiles.size() + pending_.snapshots.size() +
                    pending_.journal.size() + pending_.events.size();
        pending_ = Buffers{};
    }
    std::cerr << "gouge-server: " << detail << std::endl;
    if (on_stop_) on_stop_(step, time, detail);
}

// The journal goes first: a server killed part-way through this burst then
// leaves no series row recorded after a command whose journal row is
// missing, so replaying the journal still reproduces every row kept.
void Recorder::write(Buffers& b) {
    file_->append_journal(b.journal);
    file_->append_series(b.series);
    for (const ProfileRow& p : b.profiles) file_->append_profiles(p.step, p.time, p.profiles);
    for (const SnapshotColumns& s : b.snapshots) file_->write_snapshot(s);
    file_->append_events(b.events);
    file_->append_hashes(b.hashes);
    file_->flush();
    hash_wanted_.store(true, std::memory_order_relaxed);
}

}  // namespace gouge::service
