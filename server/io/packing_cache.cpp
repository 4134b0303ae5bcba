#include "io/packing_cache.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/scene/packing.h"
#include "io/state_file.h"

namespace gouge {

World load_or_prepare(const Scene& scene, const std::string& cache_dir,
                      const std::function<void(const std::string&)>& log) {
    char key[32];
    std::snprintf(key, sizeof key, "%016llx", static_cast<unsigned long long>(preparation_hash(scene)));
    const std::filesystem::path path = std::filesystem::path(cache_dir) / (std::string("packing-") + key + ".state");
    if (std::filesystem::exists(path)) {
        LoadedState loaded = load_state(path.string());
        if (preparation_hash(loaded.scene) == preparation_hash(scene)) {
            // The packing is shared by every fluid model (preparation_hash
            // ignores the fluid); the fluid it was saved with is another
            // scene's, and start_experiment sets this scene's.
            loaded.state.fluid = FluidState{};
            World world(scene, std::move(loaded.state));
            start_experiment(world);
            if (log) log("packing loaded from " + path.string());
            return world;
        }
        if (log) log("cached packing " + path.string() + " belongs to another scene; preparing anew");
    }
    const auto start = std::chrono::steady_clock::now();
    PreparationReport report;
    World world = prepare_layer(scene, &report, [&](long steps, double ke) {
        if (log) {
            std::ostringstream line;
            line << "preparing: " << steps << " steps, kinetic energy per grain " << ke << " E·d̄³";
            log(line.str());
        }
    });
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::filesystem::create_directories(cache_dir);
    save_state(path.string(), world);
    if (log) {
        std::ostringstream line;
        line << "prepared in " << report.steps << " steps (" << seconds << " s): porosity " << report.porosity
             << ", thickness " << report.thickness << " d̄; saved " << path.string();
        log(line.str());
    }
    return world;
}

Scene scene_from_argument(const std::string& name_or_path) {
    if (auto text = builtin_scene_json(name_or_path)) return parse_scene(*text);
    std::ifstream in(name_or_path);
    if (!in)
        throw std::runtime_error("scene '" + name_or_path + "' is neither a built-in scene (" +
                                 builtin_scene_names() + ") nor a readable file");
    std::stringstream text;
    text << in.rdbuf();
    return parse_scene(text.str());
}

}  // namespace gouge
