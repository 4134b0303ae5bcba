// gouge-bench: throughput of World::step() on a prepared layer.
//   gouge-bench --scene NAME|FILE --steps N [--warmup W] [--json] [--cache DIR] [--threads N]
// Grains count wall grains too (as LAMMPS counts atoms), so figures compare.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "core/observe.h"
#include "core/fluid/coupling.h"
#include "io/machine.h"
#include "io/packing_cache.h"
#include "preparation_guard.h"
#include "threads_option.h"

namespace {
void usage() {
    std::cerr << "usage: gouge-bench --scene NAME|FILE --steps N [--warmup W] [--json] [--cache DIR] [--threads N]\n"
                 "  --threads N: threads of the step (default: the scene's integration.threads, else every\n"
                 "  CPU the process may use (affinity mask, cgroup quota) from 4000 grains, 1 below)\n"
                 "  built-in scenes: "
              << gouge::builtin_scene_names() << "\n";
}
}  // namespace

int main(int argc, char** argv) {
    std::string scene_arg, cache = "build/cache";
    long steps = 10000, warmup = 2000;
    bool json = false;
    int threads = 0;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        auto value = [&]() -> std::string {
            if (k + 1 >= argc) {
                usage();
                std::exit(2);
            }
            return argv[++k];
        };
        if (a == "--scene") scene_arg = value();
        else if (a == "--steps") steps = std::atol(value().c_str());
        else if (a == "--warmup") warmup = std::atol(value().c_str());
        else if (a == "--cache") cache = value();
        else if (a == "--json") json = true;
        else if (a == "--threads") threads = gouge::parse_threads_option(value(), "gouge-bench");
        else if (scene_arg.empty() && a[0] != '-') scene_arg = a;
        else {
            usage();
            return 2;
        }
    }
    if (scene_arg.empty() || steps <= 0 || warmup < 0) {
        usage();
        return 2;
    }
    try {
        gouge::Scene scene = gouge::scene_from_argument(scene_arg);
        const gouge::ThreadChoice choice = gouge::choose_threads(threads, scene, gouge::cpu_budget());
        scene.integration.threads = choice.threads;
        gouge::World world = gouge::load_or_prepare(
            scene, cache,
            gouge::preparation_hooks([](const std::string& line) { std::cerr << line << "\n"; },
                                     scene.integration.threads, 0, nullptr));
        world.set_threads(scene.integration.threads);
        world.run(warmup);  // not timed, as the LAMMPS peer's warm-up run
        world.timer().reset();
        const auto start = std::chrono::steady_clock::now();
        world.run(steps);
        const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const int grains = world.grains().size();
        const double rate = static_cast<double>(grains) * steps / wall_s;
        const gouge::Observables o = gouge::observe(world);
        const auto& timer = world.timer();
        if (json) {
            std::printf("{\"scene\": \"%s\", \"grains\": %d, \"interior_grains\": %d, \"steps\": %ld, "
                        "\"wall_s\": %.6f, \"grain_steps_per_s\": %.6e, \"wall_velocity_end\": %.6e, "
                        "\"neighbour_builds\": %ld, \"peak_rss_bytes_per_grain\": %.1f, \"state_hash\": \"%016llx\", "
                        "\"threads\": %d, \"threads_source\": %s, \"stages\": {",
                        scene.name.c_str(), grains, world.grains().n_interior, steps, wall_s, rate, o.velocity,
                        world.neighbours().builds, gouge::peak_resident_bytes() / grains,
                        static_cast<unsigned long long>(world.state_hash()), world.threads(),
                        nlohmann::json(choice.source).dump().c_str());
            for (int s = 0; s < static_cast<int>(gouge::Stage::count); ++s)
                std::printf("%s\"%s\": %.4f", s ? ", " : "", gouge::stage_name(static_cast<gouge::Stage>(s)),
                            timer.seconds(static_cast<gouge::Stage>(s)) / wall_s);
            std::printf("}");
            const gouge::Coupling* fluid = world.coupling();
            if (const std::optional<gouge::SolverWork> work = fluid ? fluid->solver_work() : std::nullopt) {
                std::printf(", \"fluid\": {\"n_f\": %d, \"fluid_steps\": %ld, \"iterative_solves\": %ld, "
                            "\"sweeps\": %ld, \"factorisations\": %ld}",
                            work->n_f, work->fluid_steps, work->iterative_solves, work->sweeps, work->factorisations);
            }
            std::printf("}\n");
        } else {
            std::printf("scene %s: %d grains (%d interior), %ld steps in %.3f s on %d thread(s) (%s)\n",
                        scene.name.c_str(), grains, world.grains().n_interior, steps, wall_s, world.threads(),
                        choice.source.c_str());
            std::printf("  %.4g grain-steps/s, wall velocity %.4g d/t0 at the end\n", rate, o.velocity);
            std::printf("  peak memory %.0f bytes per grain (whole process)\n", gouge::peak_resident_bytes() / grains);
            for (int s = 0; s < static_cast<int>(gouge::Stage::count); ++s)
                std::printf("  %-11s %5.1f %%\n", gouge::stage_name(static_cast<gouge::Stage>(s)),
                            100.0 * timer.seconds(static_cast<gouge::Stage>(s)) / wall_s);
        }
    } catch (const std::exception& e) {
        std::cerr << "gouge-bench: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
