// Drained limit: with a very permeable fluid, P stays at P_inj everywhere, so
// a sheared wet layer at (sigma_n, P_inj) must slide like a dry one at
// sigma_n − P_inj under the same shear stress.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/observe.h"
#include "core/preparation/packing.h"
#include "core/fluid/pore_fluid.h"
#include "test_support.h"

namespace gouge {
namespace {

constexpr double kSigmaN = 1e-3, kPInj = 0.5e-3;
constexpr double kTauOverEffective = 0.35;  // slides steadily (as the -sliding benchmarks)

nlohmann::json layer(std::uint64_t seed, bool wet) {
    const double tau = kTauOverEffective * (kSigmaN - kPInj);
    nlohmann::json j = {
        {"grains", {{"interior", 400}, {"aspect", 1.0}, {"seed", seed}}},
        {"contact", {{"kt_over_kn", 2.0 / 7.0}, {"restitution", 0.7}, {"mu_g", 0.5}}},
        {"integration", {{"dt", 0.04}, {"skin", 0.2}}},
        {"load", {{"sigma_n", wet ? kSigmaN : kSigmaN - kPInj}, {"tau", tau}}}};
    if (wet) {
        j["load"]["p_inj"] = kPInj;
        j["fluid"] = {{"k_c", 1e-2}};  // diffusion time ~1e-6 of the momentum time
    }
    return j;
}

// Mean top-wall velocity over the second half of `steps` [d̄/t0].
double steady_velocity(World& world, long steps) {
    world.run(steps / 2);
    double sum = 0;
    const long window = steps - steps / 2;
    for (long s = 0; s < window; ++s) {
        world.step();
        sum += world.top_wall().vx;
    }
    return sum / window;
}

TEST(FluidDrained, WetLayerSlidesLikeDryAtEffectiveStress) {
    const long steps = test::sanitizer_build() ? 6000 : 30000;
    const std::uint64_t seeds[] = {11, 12, 13};
    std::vector<double> wet, dry;
    for (std::uint64_t seed : seeds) {
        // The same prepared packing (at sigma_n − P_inj) for both, so the runs
        // differ only by the fluid.
        World d = prepare_layer(parse_scene(layer(seed, false).dump()));
        World w(parse_scene(layer(seed, true).dump()), d.export_state());
        w.set_loads(Loads{kSigmaN, kTauOverEffective * (kSigmaN - kPInj), kPInj});
        wet.push_back(steady_velocity(w, steps));
        dry.push_back(steady_velocity(d, steps));
        const double p_top = observe_fluid(*w.pore_fluid()).top_pressure;
        std::printf("seed %llu: wet v = %.5g (P top %.6g), dry v = %.5g\n",
                    static_cast<unsigned long long>(seed), wet.back(), p_top, dry.back());
        EXPECT_NEAR(p_top / kPInj, 1.0, 1e-3);
    }
    auto mean = [](const std::vector<double>& v) {
        double s = 0;
        for (double x : v) s += x;
        return s / v.size();
    };
    auto spread = [&](const std::vector<double>& v) {  // sample standard deviation
        const double m = mean(v);
        double s = 0;
        for (double x : v) s += (x - m) * (x - m);
        return std::sqrt(s / (v.size() - 1));
    };
    const double difference = std::abs(mean(wet) - mean(dry));
    const double tolerance = 2.0 * std::max(spread(wet), spread(dry));
    std::printf("wet mean %.5g, dry mean %.5g, seed spread %.3g / %.3g\n", mean(wet), mean(dry),
                spread(wet), spread(dry));
    test::report("|mean v wet − mean v dry|", difference, tolerance);
    EXPECT_GT(mean(dry), 0.0);
    EXPECT_LT(difference, tolerance);
}

}  // namespace
}  // namespace gouge
