// gouge-fluid-interval: what sub-cycling the fluid (n_f > 1) changes in a
// coupled run. For each fluid interval n_f and each of R runs, a wet layer
// (from its cached packing, after a warm-up) gets a step of P_inj and is run
// for N steps; the means of V, mean P and top-wall P over the last three
// quarters are printed. Run r perturbs P_inj by r·1e-9 of itself, so the
// spread between runs at one n_f is the run-to-run spread of these chaotic
// means: a difference between intervals smaller than it is not a measurable
// effect of the interval.
//   gouge-fluid-interval --scene NAME|FILE [--intervals 1,4] [--p-inj 0.5]
//                        [--steps 40000] [--runs 3] [--cache DIR]
// --p-inj is the injected excess pressure as a fraction of sigma_n.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "core/observe.h"
#include "core/fluid/coupling.h"
#include "io/packing_cache.h"

namespace {
struct RunMeans {
    double velocity = 0, mean_pressure = 0, top_pressure = 0;
};

RunMeans run_once(const gouge::Scene& scene, const std::string& cache, double p_inj, long steps) {
    gouge::World world = gouge::load_or_prepare(scene, cache, [](const std::string&) {});
    world.run(2000);
    gouge::Loads loads = world.loads();
    loads.p_inj = p_inj;
    world.set_loads(loads);
    RunMeans sum;
    long samples = 0;
    for (long s = 1; s <= steps; ++s) {
        world.step();
        if (s <= steps / 4 || s % 50 != 0) continue;
        const gouge::FluidReadings f = world.coupling()->read(world.top_wall(), world.loads());
        sum.velocity += gouge::observe(world).velocity;
        sum.mean_pressure += f.mean_pressure;
        sum.top_pressure += f.top_pressure;
        ++samples;
    }
    return {sum.velocity / samples, sum.mean_pressure / samples, sum.top_pressure / samples};
}

void mean_and_spread(const std::vector<double>& v, double& mean, double& sd) {
    mean = 0;
    for (double x : v) mean += x / v.size();
    double var = 0;
    for (double x : v) var += (x - mean) * (x - mean) / std::max<std::size_t>(1, v.size() - 1);
    sd = std::sqrt(var);
}

int usage() {
    std::cerr << "usage: gouge-fluid-interval --scene NAME|FILE [--intervals 1,4] [--p-inj FRACTION_OF_SIGMA_N]"
                 " [--steps N] [--runs R] [--cache DIR]\n";
    return 2;
}
}  // namespace

int main(int argc, char** argv) {
    std::string scene_arg, cache = "build/cache", intervals_text = "1,4";
    double p_fraction = 0.5;
    long steps = 40000;
    int runs = 3;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if (k + 1 >= argc) return usage();
        const std::string v = argv[++k];
        if (a == "--scene") scene_arg = v;
        else if (a == "--intervals") intervals_text = v;
        else if (a == "--p-inj") p_fraction = std::atof(v.c_str());
        else if (a == "--steps") steps = std::atol(v.c_str());
        else if (a == "--runs") runs = std::atoi(v.c_str());
        else if (a == "--cache") cache = v;
        else return usage();
    }
    std::vector<int> intervals;
    std::stringstream list(intervals_text);
    for (std::string item; std::getline(list, item, ',');) intervals.push_back(std::atoi(item.c_str()));
    if (scene_arg.empty() || steps < 8 || runs < 1 || !(p_fraction >= 0 && p_fraction < 1)) return usage();
    for (int n_f : intervals)
        if (n_f < 1) return usage();
    try {
        gouge::Scene scene = gouge::scene_from_argument(scene_arg);
        if (!scene.fluid) throw std::invalid_argument("scene '" + scene.name + "' has no fluid");
        const double p_inj = p_fraction * scene.load.sigma_n;
        for (int n_f : intervals) {
            scene.fluid->n_f = n_f;
            std::vector<double> v, p, top;
            for (int r = 0; r < runs; ++r) {
                const RunMeans m = run_once(scene, cache, p_inj * (1 + 1e-9 * r), steps);
                std::printf("{\"n_f\": %d, \"run\": %d, \"velocity\": %.6e, \"mean_pressure\": %.6e, "
                            "\"top_pressure\": %.6e, \"units\": \"d/t0, E, E\"}\n",
                            n_f, r, m.velocity, m.mean_pressure, m.top_pressure);
                v.push_back(m.velocity);
                p.push_back(m.mean_pressure);
                top.push_back(m.top_pressure);
            }
            double vm, vs, pm, ps, tm, ts;
            mean_and_spread(v, vm, vs);
            mean_and_spread(p, pm, ps);
            mean_and_spread(top, tm, ts);
            std::printf("{\"n_f\": %d, \"runs\": %d, \"velocity\": [%.4e, %.2e], \"mean_pressure\": [%.4e, %.2e], "
                        "\"top_pressure\": [%.4e, %.2e], \"as\": \"[mean, sd between runs]\"}\n",
                        n_f, runs, vm, vs, pm, ps, tm, ts);
            std::fflush(stdout);
        }
    } catch (const std::exception& e) {
        std::cerr << "gouge-fluid-interval: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
