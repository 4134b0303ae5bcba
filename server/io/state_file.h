#pragma once
// Binary files holding a complete WorldState and the scene it belongs to:
// prepared packings (cached and reused by many experiments) and, with the
// service, checkpoints. Written to a temporary file and renamed, so a crash
// never leaves a half-written file under the final name.
//
// Layout (little-endian, as the machine writes it): io/state_records.h (magic,
// named records, a checksum). The scene's JSON text is the record "scene".
// docs/decisions.md says why this is not HDF5. Reading checks the framing,
// the scene and every count, index and value (io/state_check.h) before a
// World can be built from what was read.
#include <map>
#include <string>

#include "core/world.h"

namespace gouge {

// `extra`: named byte strings stored alongside (records "extra.<name>"), for
// state that lives outside the World (the service's load ramps and settings).
void save_state(const std::string& path, const World& world,
                const std::map<std::string, std::string>& extra = {});

struct LoadedState {
    Scene scene;
    WorldState state;
    std::map<std::string, std::string> extra;
};

// Larger files are refused before reading (a 64k-grain state is ~30 MB).
constexpr long kMaxStateFileBytes = 1L << 32;

// Throws std::runtime_error naming the path (or `shown`) and the problem.
LoadedState load_state(const std::string& path);
// From an open file (read from its start; the caller keeps the descriptor).
LoadedState load_state(int fd, const std::string& shown);

// The file's bytes, and back: what save_state writes and load_state reads.
std::string encode_state(const World& world, const std::map<std::string, std::string>& extra = {});
LoadedState decode_state(const std::string& bytes, const std::string& shown);

}  // namespace gouge
