#pragma once
// Binary files holding a complete WorldState and the scene it belongs to:
// prepared packings (cached and reused by many experiments) and, with the
// service, checkpoints. Written to a temporary file and renamed, so a crash
// never leaves a half-written file under the final name.
//
// Layout (little-endian, as the machine writes it): magic "GOUGEST1", then
// named records: u32 name length, name, u32 element size, u64 count, bytes.
// The scene's JSON text is the record "scene". docs/decisions.md says why this
// is not HDF5.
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

// Throws std::runtime_error naming the path and the problem.
LoadedState load_state(const std::string& path);

}  // namespace gouge
