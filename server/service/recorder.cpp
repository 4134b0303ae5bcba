#include "service/recorder.h"

#include <algorithm>

#include <iostream>

namespace gouge::service {

namespace {
// Series rows kept in memory between flushes; beyond this they are dropped
// (counted) rather than let memory grow without bound.
constexpr std::size_t kMaxBufferedRows = 1 << 20;
}  // namespace

Recorder::Recorder(std::unique_ptr<RunFile> file, std::chrono::milliseconds flush_period)
    : file_(std::move(file)), period_(flush_period) {
    thread_ = std::thread([this] { loop(); });
}

Recorder::~Recorder() { stop(); }

void Recorder::series(const Observables& o) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pending_.series.size() >= kMaxBufferedRows) {
        ++dropped_;
        return;
    }
    pending_.series.push_back(o);
}

void Recorder::profiles(long step, double time, const DepthProfiles& p) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pending_.profiles.size() >= kMaxBufferedRows) {
        ++dropped_;
        return;
    }
    pending_.profiles.push_back({step, time, p});
}

void Recorder::snapshot(SnapshotColumns&& s) {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_.snapshots.push_back(std::move(s));
}

void Recorder::journal(JournalRow&& row) {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_.journal.push_back(std::move(row));
}

void Recorder::event(EventRow&& row) {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_.events.push_back(std::move(row));
}

std::uint64_t Recorder::rows_dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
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
        try {
            write(batch);
            if (last) file_->close();
        } catch (const std::exception& e) {
            // A full disk must not take the simulation down; say so once per batch.
            std::cerr << "gouge-server: " << e.what() << "\n";
        }
        if (last) return;
    }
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
    file_->flush();
}

}  // namespace gouge::service
