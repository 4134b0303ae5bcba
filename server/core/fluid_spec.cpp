#include <nlohmann/json.hpp>

#include "core/scene_reader.h"

namespace gouge {

FluidSpec read_fluid_spec(SceneReader& reader, const Units&, bool) {
    throw SceneError(reader.key_path("<section>"), "(present)",
                     "wet scenes are not supported by this build yet");
}

nlohmann::json fluid_spec_to_json(const FluidSpec&) { return nlohmann::json::object(); }

}  // namespace gouge
