// Darcy's drag on a grain's motion relative to the solid around it
// (fluid.grain_drag, compact_coupling.h): nothing for grains moving with
// the solid, a force against the motion for a grain moving through it.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/fluid/compact_coupling.h"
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
    locate_grains(d.grid, d.grains, d.stencils);
    std::vector<double> q;
    compact_deposit(d.grid, d.grains, wall, d.stencils, d.faces, q);
    return d;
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
        const SolidVelocity u = solid_around(alone.grid, alone.faces, alone.stencils, alone.grains, moving);
        largest_at_rest = std::max({largest_at_rest, std::abs(u.x), std::abs(u.z)});
        // Away from the walls (whose faces move with them): every other grain
        // at w and this one at w + (1e-3, 1e-3): the solid around it is at w.
        const double across = alone.stencils.across[moving];
        if (across < 2.0 || across > alone.grid.nz - 4.0) continue;
        Deposited shifted = deposited([&](Grains& g) {
            for (int i = 0; i < g.n_interior; ++i) g.vx[i] = 3e-3, g.vz[i] = -1e-3;
            g.vx[moving] += 1e-3, g.vz[moving] += 1e-3;
        });
        const SolidVelocity w = solid_around(shifted.grid, shifted.faces, shifted.stencils, shifted.grains, moving);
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

// The drag on one grain moving through grains at rest, under `law`'s keys.
double drag_on_one_grain(const nlohmann::json& law) {
    const int moving = 150;
    auto one = [&](Grains& g) {
        for (int i = 0; i < g.n_interior; ++i) g.vx[i] = g.vz[i] = 0.0;
        g.vz[moving] = 1e-3;
    };
    return fluid_forces(true, one, law)[2 * moving + 1] - fluid_forces(false, one)[2 * moving + 1];
}

TEST(FluidGrainDrag, TheLawAndFactorScaleTheCoefficient) {
    const double mean = drag_on_one_grain(nlohmann::json::object());
    const double twice = drag_on_one_grain({{"grain_drag_factor", 2.0}});
    const double thrice = drag_on_one_grain({{"grain_drag_factor", 3.0}});
    const double single = drag_on_one_grain({{"grain_drag_law", "single_grain"}});
    // The exact relaxation m/dt·(1 − exp(−s·x)) of a coefficient s·γ, x =
    // γ·dt/m: against s = 1 the force is 1 + e at s = 2 and 1 + e + e² at
    // s = 3, e = exp(−x). So the factor is exact when thrice follows from twice.
    const double e = twice / mean - 1.0;
    test::report("factor 3 against factor 2's prediction", thrice / mean - (1.0 + e + e * e), 1e-9);
    EXPECT_NEAR(thrice / mean, 1.0 + e + e * e, 1e-9);
    // η/k against η·φ²/(k·(1 − φ)): s = (1 − φ)/φ² node by node, 5.3 to 2.0
    // for the layer's 3D porosities 0.35 … 0.5, interpolated to the grain.
    const double s = std::log(1.0 - single / mean * (1.0 - e)) / std::log(e);
    test::report("single_grain against mean_seepage: coefficient ratio", s, 3.0);
    EXPECT_GT(s, 2.0);
    EXPECT_LT(s, 5.3);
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

TEST(FluidGrainDrag, RefusedWhereItCannotBeExact) {
    nlohmann::json central = drag_scene(true);
    central["fluid"] = {{"grain_drag", true}};
    nlohmann::json subcycled = drag_scene(true);
    subcycled["fluid"]["n_f"] = 2;
    for (const auto& j : {central, subcycled}) {
        try {
            parse_scene(j.dump());
            ADD_FAILURE() << "accepted " << j.dump();
        } catch (const SceneError& e) {
            EXPECT_EQ(e.key(), "fluid.grain_drag");
        }
    }
}

}  // namespace
}  // namespace gouge
