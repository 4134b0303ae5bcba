#pragma once
// Outputs of a running server: diagnostics to the publisher, records to the
// run file (either may be absent).
#include "service/outputs.h"
#include "service/publisher.h"
#include "service/recorder.h"

namespace gouge::service {

class ServerOutputs : public Outputs {
  public:
    ServerOutputs(Publisher* publisher, Recorder* recorder)
        : publisher_(publisher), recorder_(recorder) {}

    void frame(v1::Frame&& f) override {
        if (publisher_) publisher_->publish(std::move(f));
    }
    void event(v1::Event&& e) override {
        if (recorder_) recorder_->event({e.step(), e.time(), e.kind(), e.detail(), e.value()});
        if (publisher_) publisher_->publish(std::move(e));
    }
    void journal(JournalRow&& row) override {
        if (recorder_) recorder_->journal(std::move(row));
    }
    void series(const Observables& o) override {
        if (recorder_) recorder_->series(o);
    }
    void profiles(long step, double time, const DepthProfiles& p) override {
        if (recorder_) recorder_->profiles(step, time, p);
    }
    void snapshot(SnapshotColumns&& s) override {
        if (recorder_) recorder_->snapshot(std::move(s));
    }
    std::string recording_stopped() const override {
        return recorder_ ? recorder_->stop_reason() : "";
    }
    bool wants_state_hash() const override { return recorder_ && recorder_->wants_state_hash(); }
    void state_hash(const HashRow& row) override {
        if (recorder_) recorder_->state_hash(row);
    }
    std::uint64_t frames_dropped() const override { return publisher_ ? publisher_->dropped() : 0; }

  private:
    Publisher* publisher_;
    Recorder* recorder_;
};

}  // namespace gouge::service
