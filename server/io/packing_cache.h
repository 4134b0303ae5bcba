#pragma once
// Prepared packings are expensive (tens of thousands of steps) and shared by
// many experiments: they are cached on disk, keyed by everything that
// determines them (preparation_hash), and reused.
#include <functional>
#include <string>

#include "core/preparation/packing.h"
#include "core/world.h"

namespace gouge {

// What a program does around a preparation (all optional).
struct PreparationHooks {
    std::function<void(const std::string&)> log;  // progress lines, every few seconds
    // Called before a packing is prepared (not when one is loaded); throws to
    // refuse, e.g. a layer too large for the memory available.
    std::function<void(const Scene&)> before_preparing;
    // Asked after every step of a preparation: true abandons it
    // (PreparationCancelled; nothing is saved).
    std::function<bool()> stop_requested;
    // Told after every step of a preparation, e.g. for a command socket
    // that answers while the layer is prepared.
    std::function<void(const PreparationProgress&)> progress;
};

// Loads the scene's prepared packing from `cache_dir`, or prepares and stores
// it. The returned world has the scene's loads applied, step 0, and slip and
// dilation measured from the prepared state.
World load_or_prepare(const Scene& scene, const std::string& cache_dir, const PreparationHooks& hooks);
World load_or_prepare(const Scene& scene, const std::string& cache_dir,
                      const std::function<void(const std::string&)>& log = nullptr);

// Reads a scene argument: a built-in name or a path to a JSON file.
Scene scene_from_argument(const std::string& name_or_path);

}  // namespace gouge
