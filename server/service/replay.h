#pragma once
// Journal replay: the commands that change the simulation (set_load, restore)
// re-applied at the steps where they took effect, with plain steps between.
// Since commands only act at step boundaries, this reproduces a run bit for bit.
#include <vector>

#include "io/run_file.h"
#include "service/processor.h"

namespace gouge::service {

// Replays `journal` on `processor` (holding the run's initial world) and
// stops at `final_step`. Throws std::runtime_error on an unreadable row.
void replay_journal(Processor& processor, const std::vector<JournalRow>& journal, long final_step);

}  // namespace gouge::service
