// gouge-demo: prepares a dry layer, steps the shear stress up until the layer
// fails, holds it there until the sliding is steady, and prints a summary.
//   gouge-demo [--scene NAME|FILE] [--out DIR] [--cache DIR]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "core/observe.h"
#include "io/packing_cache.h"

namespace {
struct Averages {
    double velocity = 0, porosity = 0, coordination = 0, coordination_no_rattlers = 0;
    double min_velocity = 1e300;  // lowest sampled velocity
    int samples = 0;
    void add(const gouge::Observables& o) {
        velocity += o.velocity;
        min_velocity = std::min(min_velocity, o.velocity);
        porosity += o.porosity;
        coordination += o.coordination;
        coordination_no_rattlers += o.coordination_no_rattlers;
        ++samples;
    }
    Averages mean() const {
        Averages m = *this;
        const double n = std::max(samples, 1);
        m.velocity /= n, m.porosity /= n, m.coordination /= n, m.coordination_no_rattlers /= n;
        return m;
    }
};

// Runs `steps` steps, sampling observables every `every` steps over the last half.
// Failure is sustained sliding: every sample of that half above the threshold.
Averages hold(gouge::World& world, long steps, long every) {
    Averages sum;
    for (long k = 0; k < steps; k += every) {
        world.run(every);
        if (k >= steps / 2) sum.add(gouge::observe(world));
    }
    return sum.mean();
}
}  // namespace

int main(int argc, char** argv) {
    std::string scene_arg = "default", out = "build/demo", cache = "build/cache";
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if ((a == "--scene" || a == "--out" || a == "--cache") && k + 1 < argc) {
            (a == "--scene" ? scene_arg : a == "--out" ? out : cache) = argv[++k];
        } else {
            std::cerr << "usage: gouge-demo [--scene NAME|FILE] [--out DIR] [--cache DIR]\n";
            return 2;
        }
    }
    try {
        const auto start = std::chrono::steady_clock::now();
        const gouge::Scene scene = gouge::scene_from_argument(scene_arg);
        gouge::World world = gouge::load_or_prepare(scene, cache, [](const std::string& line) {
            std::cout << line << std::endl;
        });
        const gouge::Units& u = scene.units;
        const double sigma_n = world.loads().sigma_n;
        // Failure: the mean top-wall velocity over a hold exceeds this many d̄ per t0.
        const double failure_velocity = 1e-3;
        const long hold_steps = std::lround(1500.0 / world.dt());  // 1500 t0 per load step
        const long sample_every = 100;
        gouge::Loads loads = world.loads();
        Averages held;
        bool failed = false;
        while (loads.tau <= 0.6 * sigma_n) {
            world.set_loads(loads);
            held = hold(world, hold_steps, sample_every);
            std::printf("tau/sigma_n = %.3f: mean wall velocity %.3e d/t0 (%.3e m/s), lowest %.3e d/t0\n",
                        loads.tau / sigma_n, held.velocity, held.velocity * u.velocity_m_s(), held.min_velocity);
            std::fflush(stdout);
            if (held.min_velocity > failure_velocity) {
                failed = true;
                break;
            }
            loads.tau += 0.02 * sigma_n;
        }
        if (!failed) throw std::runtime_error("the layer did not fail up to tau = 0.6 sigma_n");
        // Hold at the failure load until sliding is steady; report the second half.
        const Averages steady = hold(world, 3 * hold_steps, sample_every);
        const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const gouge::Observables o = gouge::observe(world);

        std::filesystem::create_directories(out);
        const std::string path = out + "/summary.json";
        std::ofstream json(path);
        json << "{\n"
             << "  \"scene\": \"" << scene.name << "\",\n"
             << "  \"grains\": " << world.grains().size() << ",\n"
             << "  \"interior_grains\": " << world.grains().n_interior << ",\n"
             << "  \"sigma_n_pa\": " << sigma_n * u.stress_pa() << ",\n"
             << "  \"failure_tau_over_sigma_n\": " << loads.tau / sigma_n << ",\n"
             << "  \"apparent_friction\": " << o.mu << ",\n"
             << "  \"steady_velocity_d_per_t0\": " << steady.velocity << ",\n"
             << "  \"steady_velocity_m_per_s\": " << steady.velocity * u.velocity_m_s() << ",\n"
             << "  \"porosity_2d\": " << steady.porosity << ",\n"
             << "  \"coordination\": " << steady.coordination << ",\n"
             << "  \"coordination_no_rattlers\": " << steady.coordination_no_rattlers << ",\n"
             << "  \"thickness_d\": " << o.thickness << ",\n"
             << "  \"simulated_time_t0\": " << world.time() << ",\n"
             << "  \"simulated_time_s\": " << world.time() * u.time_s() << ",\n"
             << "  \"wall_time_s\": " << wall_s << "\n}\n";
        std::printf("\nGouge demo: dry layer sheared past failure\n");
        std::printf("  grains                 %d (%d interior, %d in the walls)\n", world.grains().size(),
                    world.grains().n_interior, world.grains().size() - world.grains().n_interior);
        std::printf("  failure at tau/sigma_n %.3f (sigma_n = %.3g MPa)\n", loads.tau / sigma_n,
                    sigma_n * u.stress_pa() / 1e6);
        std::printf("  apparent friction mu   %.3f\n", o.mu);
        std::printf("  steady velocity        %.4g d/t0 = %.4g m/s\n", steady.velocity,
                    steady.velocity * u.velocity_m_s());
        std::printf("  porosity (2D)          %.4f\n", steady.porosity);
        std::printf("  coordination Z         %.3f (%.3f without rattlers)\n", steady.coordination,
                    steady.coordination_no_rattlers);
        std::printf("  simulated              %.4g t0 = %.4g s\n", world.time(), world.time() * u.time_s());
        std::printf("  wall time              %.1f s\n", wall_s);
        std::printf("  summary written to     %s\n", path.c_str());
    } catch (const std::exception& e) {
        std::cerr << "gouge-demo: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
