#pragma once
// Journal replay: the commands that change the simulation (set_load, restore)
// re-applied at the steps where they took effect, with plain steps between.
// Since commands only act at step boundaries, this reproduces a run bit for bit.
#include <string>
#include <vector>

#include "io/run_file.h"
#include "service/processor.h"

namespace gouge::service {

// Replays `journal` on `processor` (holding the run's initial world) and
// stops at `final_step`. Throws std::runtime_error on an unreadable row.
// Journal rows in step order only: a run without restores.
void replay_journal(Processor& processor, const std::vector<JournalRow>& journal, long final_step);

// A whole run file's record replayed in the order it was made: journal rows
// among the series rows by their series_rows place (files from before that
// column: by step, which holds without restores), every series row compared
// bit for bit, every recorded state hash compared at its row, and every
// restore's state compared with the hash its journal row recorded (a
// checkpoint changed since the run is refused by name).
struct ReplayCheck {
    std::string problem;  // "" when everything matched
    std::size_t rows = 0, hashes = 0, restores = 0;  // what was compared
};
ReplayCheck replay_and_check(Processor& processor, const std::vector<Observables>& series,
                             const std::vector<JournalRow>& journal,
                             const std::vector<HashRow>& hashes);

}  // namespace gouge::service
