#include "io/packing_cache.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/preparation/packing.h"
#include "io/state_file.h"

namespace gouge {

namespace {
// A progress line every few seconds: often at first, so that a person sees
// at once that a large layer is being prepared, then every half minute.
class ProgressLines {
public:
    explicit ProgressLines(const std::function<void(const std::string&)>& log) : log_(log) {}

    void operator()(const PreparationProgress& p) {
        if (!log_) return;
        const double seconds = elapsed();
        if (seconds < next_) return;
        next_ = seconds + (seconds < 60 ? 5 : 30);
        std::ostringstream line;
        line.precision(3);
        line << "preparing: " << p.stage << ", step " << p.steps;
        if (p.kinetic_energy_per_grain >= 0)
            line << ", kinetic energy per grain " << p.kinetic_energy_per_grain << " E·d̄³ (done below "
                 << p.ke_target << ")";
        line << ", " << std::lround(seconds) << " s";
        log_(line.str());
    }
    double elapsed() const {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    }

private:
    const std::function<void(const std::string&)>& log_;
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
    double next_ = 5;
};
}  // namespace

World load_or_prepare(const Scene& scene, const std::string& cache_dir,
                      const std::function<void(const std::string&)>& log) {
    PreparationHooks hooks;
    hooks.log = log;
    return load_or_prepare(scene, cache_dir, hooks);
}

World load_or_prepare(const Scene& scene, const std::string& cache_dir, const PreparationHooks& hooks) {
    const auto& log = hooks.log;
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
    if (hooks.before_preparing) hooks.before_preparing(scene);
    PreparationReport report;
    ProgressLines lines(log);
    World world = prepare_layer(scene, &report, [&](const PreparationProgress& p) {
        if (hooks.stop_requested && hooks.stop_requested())
            throw PreparationCancelled("preparation stopped at step " + std::to_string(p.steps) + " (" + p.stage +
                                       "); nothing was saved");
        if (hooks.progress) hooks.progress(p);
        lines(p);
    });
    const double seconds = lines.elapsed();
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
