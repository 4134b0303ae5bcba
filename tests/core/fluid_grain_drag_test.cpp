// Darcy's drag on a grain's motion relative to the solid around it
// (fluid.grain_drag, compact_drag.h): nothing for grains moving with
// the solid, a force against the motion for a grain moving through it.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <nlohmann/json.hpp>

#include "core/fluid/compact_drag.h"
#include "core/fluid/pore_fluid.h"
#include "core/preparation/packing.h"
#include "test_support.h"

namespace gouge {
namespace {

nlohmann::json drag_scene(bool drag, const nlohmann::json& law = nlohmann::json::object()) {
    nlohmann::json fluid = test::fluid_form("cells");
    fluid["k_c"] = 1e-8;
    fluid["grain_drag"] = drag;
    fluid.update(law);
    return {{"name", "grain-drag"}, {"grains", {{"interior", 300}, {"seed", 5}}}, {"fluid", fluid}};
}

// The fluid forces on the grains of `world` moving at the velocities `set`
// gives them, with or without the drag, as one fluid step computes them.
std::vector<double> fluid_forces(bool drag, const std::function<void(Grains&)>& set,
                                 const nlohmann::json& law = nlohmann::json::object()) {
    World world = prepare_layer(parse_scene(drag_scene(drag, law).dump()));
    Grains g = world.grains();
    TopWall wall = world.top_wall();
    wall.vz = 0.0;  // the top face moves with the wall: at rest, with the grains' z velocity
    set(g);
    PoreFluid fluid(world.scene(), g, wall, world.scene().box_length(), world.pore_fluid()->state());
    for (int i = 0; i < g.size(); ++i) g.fx[i] = g.fz[i] = 0.0;
    fluid.apply(g, wall, world.loads(), world.scene().box_length(), world.dt(), 0);
    fluid.add_grain_forces(g, 0, g.n_interior);
    std::vector<double> f;
    for (int i = 0; i < g.n_interior; ++i) f.insert(f.end(), {g.fx[i], g.fz[i]});
    return f;
}

TEST(FluidGrainDrag, NothingForGrainsMovingWithTheSolid) {
    auto rigid = [](Grains& g) {
        for (int i = 0; i < g.n_interior; ++i) g.vx[i] = 1e-3, g.vz[i] = 0.0;
    };
    const std::vector<double> with = fluid_forces(true, rigid), without = fluid_forces(false, rigid);
    double largest = 0;
    for (std::size_t k = 0; k < with.size(); ++k) largest = std::max(largest, std::abs(with[k] - without[k]));
    // A rigid motion is the same velocity on every face (U_f = Σ w V u / Σ w V),
    // so the relative velocity is rounding of 1e-3: against 5.6e-4 E·d̄² for one
    // grain moving as fast through grains at rest (below).
    test::report("rigid motion: largest drag [E·d̄²]", largest, 1e-15);
    EXPECT_LE(largest, 1e-15);
}

TEST(FluidGrainDrag, OpposesAGrainMovingThroughTheSolid) {
    const int moving = 150;
    auto one = [&](Grains& g) {
        for (int i = 0; i < g.n_interior; ++i) g.vx[i] = g.vz[i] = 0.0;
        g.vz[moving] = 1e-3;  // [d̄/t0], through grains at rest
    };
    const std::vector<double> with = fluid_forces(true, one), without = fluid_forces(false, one);
    const double drag_z = with[2 * moving + 1] - without[2 * moving + 1];
    // γ = V·η·φ²/(k(1 − φ)) with k = k_c·φ³/(1 − φ)² (φ ≈ 0.4 here, k ≈ 3e-9)
    // on the whole relative velocity, since the solid around the grain
    // leaves the grain out: about 1e-3 E·d̄² at 1e-3 d̄/t0.
    test::report("drag on the moving grain [E·d̄²]", drag_z, 0.0);
    EXPECT_LT(drag_z, 0.0);
    EXPECT_GT(-drag_z, 1e-4);
    EXPECT_LT(std::abs(with[2 * moving] - without[2 * moving]), 0.1 * std::abs(drag_z)) << "along x: little";
}

// The solid around a grain, straight from a deposit on a 1 d̄ cell grid, with
// the grains at the velocities `set` gives them.
struct Deposited {
    Grains grains;
    FluidGrid grid;
    GrainStencils stencils;
    FaceDeposit faces;
};

Deposited deposited(const std::function<void(Grains&)>& set) {
    World world = prepare_layer(parse_scene(drag_scene(true).dump()));
    Deposited d{world.grains(), {}, {}, {}};
    TopWall wall = world.top_wall();
    wall.vz = 0.0;
    set(d.grains);
    const double z0 = bottom_face_z(d.grains);
    d.grid = FluidGrid::build(world.scene().box_length(), z0, top_face_z(wall) - z0, 1.0, GridLayout::cells);
    locate_grains(d.grid, d.grains, d.stencils, nullptr, true);
    std::vector<double> q;
    compact_deposit(d.grid, d.grains, wall, d.stencils, d.faces, q);
    return d;
}

// The solid around grain p of a deposit, as the drag's terms give it.
struct SolidVelocity {
    double x, z;
};

SolidVelocity solid_around(const Deposited& d, int p) {
    const std::vector<double> drag(d.grid.size(), 1.0);
    std::vector<double> fx, fz;
    GrainDrag grain_drag;
    grain_drag.apply(d.grid, d.faces, d.stencils, drag, d.grains, 0.02, fx, fz);
    const DragTerms t = grain_drag.terms();
    return {t.solid_vx[p], t.solid_vz[p]};
}

TEST(FluidGrainDrag, TheSolidAroundAGrainLeavesTheGrainOut) {
    // One grain moving through grains at rest: the solid around it is at rest,
    // whatever its own share of its faces. Its own terms cancel to rounding of
    // its momentum (not to the bit: the compiler may fuse a product and a
    // sum into one rounding on one side and not on the other), 1e-15 of 2e-3.
    double largest_at_rest = 0.0, largest_shifted = 0.0;
    int checked = 0;
    for (int moving = 20; moving < 300; moving += 20) {
        Deposited alone = deposited([&](Grains& g) {
            for (int i = 0; i < g.n_interior; ++i) g.vx[i] = g.vz[i] = 0.0;
            g.vx[moving] = 1e-3, g.vz[moving] = 2e-3;
        });
        const SolidVelocity u = solid_around(alone, moving);
        largest_at_rest = std::max({largest_at_rest, std::abs(u.x), std::abs(u.z)});
        // Away from the walls (whose faces move with them): every other grain
        // at w and this one at w + (1e-3, 1e-3): the solid around it is at w.
        const double across = alone.stencils.across[moving];
        if (across < 2.0 || across > alone.grid.nz - 4.0) continue;
        Deposited shifted = deposited([&](Grains& g) {
            for (int i = 0; i < g.n_interior; ++i) g.vx[i] = 3e-3, g.vz[i] = -1e-3;
            g.vx[moving] += 1e-3, g.vz[moving] += 1e-3;
        });
        const SolidVelocity w = solid_around(shifted, moving);
        largest_shifted = std::max({largest_shifted, std::abs(w.x - 3e-3), std::abs(w.z + 1e-3)});
        ++checked;
    }
    test::report("solid around a grain moving through grains at rest [d̄/t0]", largest_at_rest, 2e-18);
    test::report("solid around a grain moving through a moving solid, off its velocity [d̄/t0]",
                 largest_shifted, 1e-16);
    EXPECT_LE(largest_at_rest, 2e-18);
    EXPECT_GT(checked, 5);
    EXPECT_LE(largest_shifted, 1e-16);
}

// The reaction: what a grain's drag takes from it the grains around it get,
// so that on random velocities (walls at rest) the drag's total force is
// what the walls take and its power is exactly −Σ rate·|u − U|² ≤ 0 (per axis).
TEST(FluidGrainDrag, PushesTheGrainsAroundAndOnlyDissipates) {
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> speed(-1e-3, 1e-3);
    Deposited d = deposited([&](Grains& g) {
        for (int i = 0; i < g.n_interior; ++i) g.vx[i] = speed(rng), g.vz[i] = speed(rng);
    });
    const int n = d.grains.n_interior;
    std::vector<double> drag(d.grid.size(), 2e7), fx, fz;  // [E·t0/d̄²], about the layer's at k_c 1e-8
    const double dt = 0.02;
    GrainDrag grain_drag;
    const double on_top_wall = grain_drag.apply(d.grid, d.faces, d.stencils, drag, d.grains, dt, fx, fz);
    const DragTerms t = grain_drag.terms();
    double power = 0.0, dissipation = 0.0, scale = 0.0, sum_x = 0.0, lost_x = 0.0, sum_z = on_top_wall;
    for (int p = 0; p < n; ++p) {
        power += fx[p] * d.grains.vx[p] + fz[p] * d.grains.vz[p];
        const double rx = d.grains.vx[p] - t.solid_vx[p], rz = d.grains.vz[p] - t.solid_vz[p];
        dissipation += t.rate_x[p] * rx * rx + t.rate_z[p] * rz * rz;
        scale += t.rate_x[p] * d.grains.vx[p] * d.grains.vx[p] + t.rate_z[p] * d.grains.vz[p] * d.grains.vz[p];
        sum_x += fx[p];
        sum_z += fz[p];
        lost_x += std::abs(t.rate_x[p] * rx);
    }
    test::report("drag power + dissipation, of the terms' scale", (power + dissipation) / scale, 1e-12);
    EXPECT_LT(power, 0.0);
    EXPECT_NEAR(power, -dissipation, 1e-12 * scale);
    // Along x no face is a wall's: every share stays among the grains.
    test::report("drag's total x force, of what the grains lose", sum_x / lost_x, 1e-12);
    EXPECT_LT(std::abs(sum_x), 1e-12 * lost_x);
    // Along z the walls take theirs: the top wall's is returned, the fixed
    // bottom wall's is what is left, and it is as small as the grains at the
    // bottom make it (not zero): here it is named, not checked to vanish.
    std::printf("[ measured ] drag's z force on grains and top wall, of what the grains lose: %.2e\n", sum_z / lost_x);
}

// The relaxation's share against the exact (1 − e^(−x))/x, from where the
// drag is γV (x → 0) to where it is μ/dt (x ≫ 1): never above it (no
// overshoot), within 2.5e-5 of it (the Taylor sum's remainder, largest near
// x = 7), and to rounding where x < 0.1 or x > 50.
TEST(FluidGrainDrag, TheRelaxationIsTheExponentialsToItsSumsRemainder) {
    double worst = 0.0, worst_small = 0.0, worst_large = 0.0;
    int above = 0;
    for (double x = 1e-12; x < 1e12; x *= 1.01) {
        const double exact = -std::expm1(-x) / x, share = relaxed_share(x);
        const double off = std::abs(share / exact - 1.0);
        worst = std::max(worst, off);
        if (x < 0.1) worst_small = std::max(worst_small, off);
        if (x > 50.0) worst_large = std::max(worst_large, off);
        above += share > exact * (1 + 4e-16);
    }
    test::report("relaxation against the exact share, largest relative miss", worst, 2.6e-5);
    test::report("where x < 0.1", worst_small, 1e-15);
    test::report("where x > 50", worst_large, 1e-15);
    EXPECT_LE(worst, 2.6e-5);
    EXPECT_LE(worst_small, 1e-15);
    EXPECT_LE(worst_large, 1e-15);
    EXPECT_EQ(above, 0) << "above the exact share: the pair would overshoot";
}

// The drag's coefficient per node under `law`'s keys, and the nodes' porosity.
std::pair<std::vector<double>, std::vector<double>> coefficients(const nlohmann::json& law) {
    World world = prepare_layer(parse_scene(drag_scene(true, law).dump()));
    const PoreFluid& fluid = *world.pore_fluid();
    return {fluid.grain_drag_coefficients(), fluid.state().porosity};
}

TEST(FluidGrainDrag, TheLawAndFactorScaleTheCoefficient) {
    const auto [mean, phi] = coefficients({{"grain_drag_law", "mean_seepage"}});
    const auto twice = coefficients({{"grain_drag_law", "mean_seepage"}, {"grain_drag_factor", 2.0}}).first;
    const auto single = coefficients(nlohmann::json::object()).first;  // the default law
    ASSERT_EQ(mean.size(), phi.size());
    ASSERT_FALSE(mean.empty());
    // η·φ²/(k·(1 − φ)) against η/k: node by node (1 − φ)/φ², 2.0 to 5.3 for
    // the layer's 3D porosities 0.35 … 0.5; the factor multiplies.
    double worst_factor = 0.0, worst_law = 0.0, lowest = 1e300, highest = 0.0;
    for (std::size_t k = 0; k < mean.size(); ++k) {
        worst_factor = std::max(worst_factor, std::abs(twice[k] / mean[k] - 2.0));
        const double ratio = single[k] / mean[k];
        worst_law = std::max(worst_law, std::abs(ratio / ((1 - phi[k]) / (phi[k] * phi[k])) - 1.0));
        lowest = std::min(lowest, ratio);
        highest = std::max(highest, ratio);
    }
    test::report("factor 2 against twice the coefficient", worst_factor, 1e-15);
    test::report("single_grain against mean_seepage·(1 − φ)/φ², relative", worst_law, 1e-14);
    EXPECT_LE(worst_factor, 1e-15);
    EXPECT_LE(worst_law, 1e-14);
    EXPECT_GT(lowest, 1.0);
    std::printf("[ measured ] single_grain/mean_seepage per node: %.2f to %.2f\n", lowest, highest);
}

TEST(FluidGrainDrag, ItsShapeIsRefusedWithoutIt) {
    for (const auto& [key, value] : {std::pair<std::string, nlohmann::json>{"grain_drag_law", "single_grain"},
                                     {"grain_drag_factor", 10.0}}) {
        try {
            parse_scene(drag_scene(false, {{key, value}}).dump());
            ADD_FAILURE() << "accepted " << key << " without fluid.grain_drag";
        } catch (const SceneError& e) {
            EXPECT_EQ(e.key(), "fluid." + key);
        }
    }
}

TEST(FluidGrainDrag, NeedsTheCompactCoupling) {
    nlohmann::json central = drag_scene(true);
    central["fluid"] = {{"coupling", "central"}, {"grain_drag", true}};
    try {
        parse_scene(central.dump());
        ADD_FAILURE() << "accepted " << central.dump();
    } catch (const SceneError& e) {
        EXPECT_EQ(e.key(), "fluid.grain_drag");
    }
}

// Sub-cycled, the pressure forces are held between fluid steps but the drag
// is not: each step deposits the faces' solid again and drags the present
// velocities. At the fluid step's velocities a step between gives the fluid
// step's force; a grain moving three times as fast feels three times the drag.
TEST(FluidGrainDrag, SubCycledItDragsThePresentVelocity) {
    nlohmann::json j = drag_scene(true);
    j["fluid"]["n_f"] = 2;
    World world = prepare_layer(parse_scene(j.dump()));
    Grains g = world.grains();
    TopWall wall = world.top_wall();
    wall.vz = 0.0;
    const int moving = 150;
    for (int i = 0; i < g.n_interior; ++i) g.vx[i] = g.vz[i] = 0.0;
    g.vz[moving] = 1e-3;
    PoreFluid fluid(world.scene(), g, wall, world.scene().box_length(), world.pore_fluid()->state());
    auto force_z = [&](long step) {
        for (int i = 0; i < g.size(); ++i) g.fx[i] = g.fz[i] = 0.0;
        fluid.apply(g, wall, world.loads(), world.scene().box_length(), world.dt(), step);
        fluid.add_grain_forces(g, 0, g.n_interior);
        return g.fz[moving];
    };
    const double at_fluid_step = force_z(0);
    const double held_same = force_z(1);
    EXPECT_EQ(held_same, at_fluid_step) << "between fluid steps, at the same velocities: the same force";
    g.vz[moving] = 3e-3;  // faster through the same solid: three times the drag
    const double held_faster = force_z(1);
    g.vz[moving] = 0.0;   // at rest with the solid around it: the pressure force alone
    const double held_at_rest = force_z(1);
    const double drag_slow = at_fluid_step - held_at_rest, drag_fast = held_faster - held_at_rest;
    test::report("sub-cycled drag at 3e-3 against 1e-3 d̄/t0", drag_fast / drag_slow, 1e-12);
    EXPECT_LT(drag_slow, 0.0);
    EXPECT_NEAR(drag_fast / drag_slow, 3.0, 1e-9);
}

}  // namespace
}  // namespace gouge
