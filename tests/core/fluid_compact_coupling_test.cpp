// The central-difference coupling cannot see a pressure that alternates from
// row to row: the force at a node reads the rows on either side, which
// agree. The compact coupling reads neighbouring rows (compact_coupling.h),
// so the same field pushes every grain. docs/fluid.md, "An odd-even mode of
// the coupling".
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/fluid/model_choice.h"
#include "core/fluid/pore_fluid.h"
#include "core/preparation/packing.h"
#include "test_support.h"

namespace gouge {
namespace {

// The largest |fluid force| on an interior grain [E·d̄²] when the pressure is
// `amplitude` on odd rows and 0 on even ones, uniform along each row.
double largest_force_of_alternating_rows(const char* coupling, double amplitude) {
    const nlohmann::json j = {{"name", "odd-even"},
                              {"grains", {{"interior", 300}, {"seed", 5}}},
                              {"fluid", {{"k_c", 1e-6}, {"coupling", coupling}}}};
    World world = prepare_layer(parse_scene(j.dump()));
    FluidState state = world.pore_fluid()->state();
    for (int row = 0; row < state.nz; ++row)
        for (int i = 0; i < state.nx; ++i) state.pressure[row * state.nx + i] = row % 2 ? amplitude : 0.0;
    state.grain_fx.clear();
    state.grain_fz.clear();
    Grains g = world.grains();
    TopWall wall = world.top_wall();
    PoreFluid fluid(world.scene(), g, wall, world.scene().box_length(), state);
    for (int i = 0; i < g.size(); ++i) g.fx[i] = g.fz[i] = 0.0;
    fluid.add_forces(g, wall);
    double largest = 0.0;
    for (int i = 0; i < g.n_interior; ++i) largest = std::max(largest, std::hypot(g.fx[i], g.fz[i]));
    return largest;
}

TEST(FluidCompactCoupling, SeesThePressureModeTheCentralFormCannot) {
    const double amplitude = 1e-4;  // [E]
    // Central: every node's difference is between two rows of the same
    // parity, so every force is exactly zero (no rounding enters: the two
    // pressures are equal).
    const double central = largest_force_of_alternating_rows("central", amplitude);
    test::report("central form: largest grain force of the alternating mode", central, 0.0);
    EXPECT_EQ(central, 0.0);
    // Compact: a grain of volume ~0.5 d̄³ between two rows feels about
    // V·ΔP/((1 − φ)·dz) ≈ 0.5·1e-4/(0.8·2) ≈ 3e-5; a tenth of that is a
    // conservative floor for the largest of 300.
    const double compact = largest_force_of_alternating_rows("compact", amplitude);
    test::report("compact form: largest grain force of the alternating mode", compact, 3e-6);
    EXPECT_GT(compact, 3e-6);
}

// Info's note, where diffusion is slow against the grains (t_diff/zeta_v ≥
// 0.1), gives the form's measured consolidation miss and warns unless the
// form passed, naming the one that did; a form not measured is said to be
// so; where diffusion is fast nothing is added.
TEST(FluidCompactCoupling, InfoWarnsWhereTheCouplingCarriesThePressure) {
    auto choice = [](double k_c, nlohmann::json fluid) {
        fluid["k_c"] = k_c;
        const nlohmann::json j = {
            {"name", "coupling-note"}, {"grains", {{"interior", 300}, {"seed", 5}}}, {"fluid", fluid}};
        return assess_fluid_model(prepare_layer(parse_scene(j.dump())));
    };
    const FluidModelChoice validated = choice(1e-8, nlohmann::json::object());  // the default
    ASSERT_GE(validated.ratio, kCouplingRatioLimit) << validated.note;
    EXPECT_FALSE(validated.coupling_poor) << validated.note;
    EXPECT_NE(validated.note.find("passed it"), std::string::npos) << validated.note;
    const FluidModelChoice central = choice(1e-8, test::fluid_form("central"));
    EXPECT_TRUE(central.coupling_poor);
    EXPECT_NE(central.note.find("missed the consolidation curve by 0.50–1.7"), std::string::npos) << central.note;
    EXPECT_NE(central.note.find("grain_drag_law \"single_grain\" followed it"), std::string::npos) << central.note;
    const FluidModelChoice undragged = choice(1e-8, test::fluid_form("cells"));
    EXPECT_TRUE(undragged.coupling_poor) << undragged.note;
    EXPECT_NE(undragged.note.find("by 0.17–0.33"), std::string::npos) << undragged.note;
    // A drag of another factor is said not to be measured: never given
    // another form's figure.
    nlohmann::json five = test::fluid_form("validated");
    five["grain_drag_factor"] = 5.0;
    const FluidModelChoice unmeasured = choice(1e-8, five);
    EXPECT_TRUE(unmeasured.coupling_poor) << unmeasured.note;
    EXPECT_NE(unmeasured.note.find("times 5)) was not put to it"), std::string::npos) << unmeasured.note;
    const FluidModelChoice fast = choice(1e-5, nlohmann::json::object());
    ASSERT_LT(fast.ratio, kCouplingRatioLimit) << fast.note;
    EXPECT_FALSE(fast.coupling_poor) << fast.note;
    EXPECT_EQ(fast.note.find("consolidation"), std::string::npos) << fast.note;
}

// The central form needs wall rows: asked for on cells, the scene is refused
// naming the key.
TEST(FluidCompactCoupling, CentralCouplingOnCellsIsRefusedByName) {
    const nlohmann::json j = {{"name", "central-cells"},
                              {"grains", {{"interior", 300}}},
                              {"fluid", {{"coupling", "central"}, {"grid", "cells"}}}};
    try {
        parse_scene(j.dump());
        FAIL() << "accepted the central coupling on cells";
    } catch (const SceneError& e) {
        EXPECT_EQ(e.key(), "fluid.grid");
        EXPECT_NE(std::string(e.what()).find("wall_rows"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace gouge

namespace gouge {
namespace {

// The default is the form that passes the consolidation test; a scene that
// names the central coupling gets its wall rows and no drag; a recorded
// scene keeps its form: written, a scene names the form's keys, and read back
// as recorded it is the same form. A scene recorded before the passing form
// was the default names none of them, and reads as the central form it ran.
TEST(FluidForm, ARecordedSceneKeepsItsForm) {
    const Scene validated = parse_scene(R"({"fluid": {}})");
    EXPECT_EQ(validated.fluid->coupling, "compact");
    EXPECT_EQ(validated.fluid->grid, "cells");
    EXPECT_EQ(validated.fluid->spacing, 2.0);
    EXPECT_TRUE(validated.fluid->grain_drag);
    EXPECT_EQ(validated.fluid->grain_drag_law, "single_grain");
    const Scene central = parse_scene(R"({"fluid": {"coupling": "central"}})");
    EXPECT_EQ(central.fluid->grid, "wall_rows");
    EXPECT_FALSE(central.fluid->grain_drag);
    // The compact coupling named alone: the rest of the passing form.
    const Scene compact = parse_scene(R"({"fluid": {"coupling": "compact"}})");
    EXPECT_EQ(compact.fluid->grid, "cells");
    EXPECT_TRUE(compact.fluid->grain_drag);
    const Scene back = parse_recorded_scene(scene_to_json(validated));
    EXPECT_EQ(back.fluid->coupling, "compact");
    EXPECT_EQ(back.fluid->grid, "cells");
    EXPECT_EQ(back.fluid->spacing, 2.0);
    EXPECT_TRUE(back.fluid->grain_drag);
    EXPECT_EQ(back.fluid->grain_drag_law, "single_grain");
    const Scene central_back = parse_recorded_scene(scene_to_json(central));
    EXPECT_EQ(central_back.fluid->coupling, "central");
    EXPECT_EQ(central_back.fluid->grid, "wall_rows");
    EXPECT_FALSE(central_back.fluid->grain_drag);
    // Recorded before: no form keys (the central one), or the compact
    // coupling with a drag and no law (then mean_seepage was the default).
    const Scene old = parse_recorded_scene(R"({"fluid": {"k_c": 1e-6}})");
    EXPECT_EQ(old.fluid->coupling, "central");
    EXPECT_EQ(old.fluid->grid, "wall_rows");
    EXPECT_FALSE(old.fluid->grain_drag);
    const Scene old_compact = parse_recorded_scene(R"({"fluid": {"coupling": "compact"}})");
    EXPECT_EQ(old_compact.fluid->grid, "wall_rows");
    EXPECT_FALSE(old_compact.fluid->grain_drag);
    const Scene old_drag =
        parse_recorded_scene(R"({"fluid": {"coupling": "compact", "grid": "cells", "grain_drag": true}})");
    EXPECT_EQ(old_drag.fluid->grain_drag_law, "mean_seepage");
}

}  // namespace
}  // namespace gouge
