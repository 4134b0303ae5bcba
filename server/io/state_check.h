#pragma once
// Checks a state read from a file (a checkpoint or a prepared packing) before
// a World is built from it. The World trusts its state: an index out of
// range, a column of the wrong length or a NaN radius would corrupt memory or
// poison the run, so every one of them is refused here, naming the record,
// the element, the value and what is allowed:
//
//   counts   interior, bottom and top rows as the scene says; every grain
//            column as long as the grains; ids a permutation; kinds in order
//   lists    row_start from 0, non-decreasing, ending at the pair count;
//            partners valid grain indices other than their row; one spring
//            and damping value per pair
//   physics  every value finite; radii, masses and the wall's mass positive;
//            inverse masses and inertias non-negative; the layer no thicker
//            than its grains could make it (the neighbour grid is sized by it)
//   fluid    only in a wet scene; a grid whose node count matches its shape
//            (coupled: nx as the scene's spacing gives it; undrained: 1×1);
//            held forces absent or one per grain
//   scalars  step and time non-negative, loads finite with sigma_n > 0
#include <string>

#include "core/world.h"

namespace gouge {

// Throws std::runtime_error("state file SHOWN: ...").
void check_state(const Scene& scene, const WorldState& state, const std::string& shown);

}  // namespace gouge
