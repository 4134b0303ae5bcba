#pragma once
// Where the simulation thread sends what it produces. The server fans these
// out to the publisher (PUB socket) and the recorder (run file); tests and
// journal replay use the do-nothing base. Implementations must return quickly:
// they run between steps.
#include <cstdint>
#include <string>

#include "core/observe.h"
#include "gouge.pb.h"
#include "io/run_file.h"

namespace gouge::service {

class Outputs {
  public:
    virtual ~Outputs() = default;
    virtual void frame(v1::Frame&&) {}
    virtual void event(v1::Event&&) {}
    virtual void journal(JournalRow&&) {}
    virtual void series(const Observables&) {}
    virtual void profiles(long /*step*/, double /*time*/, const DepthProfiles&) {}
    virtual void snapshot(SnapshotColumns&&) {}
    // The run file takes a World::state_hash once per flush: asked for here
    // before a series row, given with state_hash().
    virtual bool wants_state_hash() const { return false; }
    virtual void state_hash(const HashRow&) {}
    // Why the run file stopped recording early ("" while it records).
    virtual std::string recording_stopped() const { return ""; }
    virtual std::uint64_t frames_dropped() const { return 0; }
};

}  // namespace gouge::service
