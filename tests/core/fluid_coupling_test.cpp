// The pore fluid coupled to a small prepared packing: undrained compaction,
// effective stress, conservation, dry scenes without fluid, restore, extremes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "core/observe.h"
#include "core/preparation/packing.h"
#include "core/fluid/pore_fluid.h"
#include "test_support.h"

namespace gouge {
namespace {

bool sanitizer_build() { return std::getenv("GOUGE_SANITIZER_BUILD") != nullptr; }

nlohmann::json small_scene(double tau_over_sigma_n) {
    return {{"name", "fluid-test"},
            {"grains", {{"interior", 300}, {"aspect", 1.0}, {"seed", 3}}},
            {"contact", {{"kt_over_kn", 2.0 / 7.0}, {"restitution", 0.7}, {"mu_g", 0.5}}},
            {"integration", {{"dt", 0.04}, {"skin", 0.2}}},
            {"load", {{"sigma_n", 1e-3}, {"tau_over_sigma_n", tau_over_sigma_n}}}};
}

World prepared(const nlohmann::json& j) { return prepare_layer(parse_scene(j.dump())); }

double area_mean_pressure(const PoreFluid& f) { return observe_fluid(f).mean_pressure; }

double area_mean_porosity(const PoreFluid& f) {
    const FluidGrid& g = f.grid();
    double sum = 0, area = 0;
    for (int j = 0; j < g.nz; ++j)
        for (int i = 0; i < g.nx; ++i) {
            sum += g.node_area(j) * f.state().porosity[g.index(i, j)];
            area += g.node_area(j);
        }
    return sum / area;
}

TEST(FluidCoupling, DrySceneHasNoFluid) {
    World world = prepared(small_scene(0.2));
    EXPECT_EQ(world.pore_fluid(), nullptr);
    EXPECT_TRUE(world.export_state().fluid.empty());
    world.timer().reset();
    world.run(20);
    EXPECT_EQ(world.timer().calls(Stage::fluid), 0);
}

// Undrained: the frozen packing (grains and top wall moved by hand, no DEM
// dynamics) is compacted affinely by eps with no flow through either wall.
// Expected mean rise −eps_v/(beta·phi); tolerance 3% (phi changes by ~eps).
TEST(FluidCoupling, UndrainedCompactionRaisesPressure) {
    nlohmann::json j = small_scene(0.0);
    j["fluid"] = {{"k_c", 1e-4}, {"p_initial", 0.0}};  // permeable: P evens out inside the layer
    World world = prepared(j);
    PoreFluid* fluid = world.mutable_pore_fluid();
    ASSERT_NE(fluid, nullptr);
    fluid->set_bottom_sealed(true);
    Grains& g = world.mutable_grains();
    TopWall& wall = world.mutable_top_wall();
    const double z0 = fluid->grid().z0, h0 = fluid->grid().height;
    const double eps = -2e-4, steps = 400, dt = 0.04;
    const double rate = eps / (steps * dt);  // volumetric strain rate (compaction < 0)
    for (int s = 0; s < steps; ++s) {
        for (int i = 0; i < g.size(); ++i) {
            g.vx[i] = 0;
            g.vz[i] = g.kind[i] == GrainKind::bottom_wall ? 0.0 : rate * (g.z[i] - z0 + 0.5);
        }
        wall.vz = rate * (wall.z - z0 + 0.5);
        for (int i = 0; i < g.size(); ++i) g.z[i] += dt * g.vz[i];
        wall.z += dt * wall.vz;
        fluid->advance(g, wall, 0.0, dt);
    }
    const double eps_v = fluid->grid().height / h0 - 1;
    const double expected = -eps_v / (fluid->spec().beta * area_mean_porosity(*fluid));
    const double got = area_mean_pressure(*fluid);
    std::printf("undrained: eps_v = %.4g, P = %.6g, expected %.6g, error %.3g\n", eps_v, got,
                expected, got / expected - 1);
    EXPECT_NEAR(got / expected, 1.0, 0.03);
}

// Effective stress: a static wet layer at uniform P = 0.5·sigma_n; the grain
// contacts on the top wall carry sigma_n − P. Tolerance 1% (time average of
// the residual vibration).
TEST(FluidCoupling, ContactsCarryEffectiveStress) {
    nlohmann::json j = small_scene(0.0);
    j["load"]["p_inj"] = 0.5e-3;
    j["fluid"] = {{"k_c", 1e-4}};  // permeable: P stays uniform at P_inj
    World world = prepared(j);
    ASSERT_NE(world.pore_fluid(), nullptr);
    // Back to rest after the sudden load change (as in preparation), then free.
    world.set_damping(world.scene().preparation.damping);
    world.run(20000);
    world.set_damping(0.0);
    world.run(2000);
    double sum = 0;
    const int n = 2000;
    for (int s = 0; s < n; ++s) {
        world.step();
        sum += world.top_wall().contact_fz / world.box_length();
    }
    const double carried = sum / n;
    const FluidReadings o = observe_fluid(*world.pore_fluid());
    const double expected = world.loads().sigma_n - o.top_pressure;
    std::printf(
        "effective stress: contacts %.6g, sigma_n − P %.6g (P top %.6g, mean %.6g), error %.3g\n",
        carried, expected, o.top_pressure, o.mean_pressure, carried / expected - 1);
    EXPECT_NEAR(o.top_pressure / 0.5e-3, 1.0, 0.01);
    EXPECT_NEAR(carried / expected, 1.0, 0.01);
}

// Conservation with no flow through either wall: at every fluid step the grid
// sum of beta·phi·dP/dt (Eulerian: stretching removed) equals −Σ div(u_s), to
// rounding: 1e-12 of the summed magnitudes of the per-node terms, the scale of
// the sums' rounding error (the signed sums themselves nearly cancel whenever
// the top wall's velocity crosses zero). The solver's global mass correction
// makes this independent of its sweep tolerance.
void check_sealed_layer_conserves_mass(int n_f, double k_c, const char* coupling = "central") {
    nlohmann::json j = small_scene(0.45);
    j["fluid"] = {{"k_c", k_c}, {"n_f", n_f}, {"coupling", coupling}};
    World world = prepared(j);
    PoreFluid* fluid = world.mutable_pore_fluid();
    ASSERT_NE(fluid, nullptr);
    fluid->set_bottom_sealed(true);
    const long steps = sanitizer_build() ? 500 : 10000;
    double worst = 0, largest = 0;
    for (long s = 0; s < steps; ++s) {
        world.step();
        const FluidBudget& b = fluid->last_budget();
        const double size = b.magnitude + 1e-300;
        const double imbalance = std::abs(b.storage_rate - b.stretching + b.solid_source);
        worst = std::max(worst, imbalance / size);
        largest = std::max(largest, std::abs(b.solid_source));
        ASSERT_LT(imbalance, 1e-12 * size) << "step " << s;
    }
    const FluidSolver& solver = fluid->solver();
    std::printf(
        "conservation, n_f = %d, k_c = %g: %ld steps, worst relative imbalance %.3g (largest |sum div u_s| "
        "%.3g), slip %.3g; %ld matrix-free solves (%.1f iterations each), %ld factorisations\n",
        n_f, k_c, steps, worst, largest, observe(world).slip, solver.iterative_solves(),
        solver.sweeps() / std::max(1.0, double(solver.iterative_solves())), solver.factorisations());
    EXPECT_GT(largest, 0.0);
}

TEST(FluidCoupling, SealedLayerConservesFluidMass) { check_sealed_layer_conserves_mass(1, 5e-9); }

// The same, sub-cycled (n_f = 4) and permeable (k_c = 3e-4 d̄²): the fluid
// steps are past the Jacobi threshold, so every one is solved by conjugate
// gradients (about 44 iterations each).
TEST(FluidCoupling, SubcycledSealedLayerConservesFluidMass) { check_sealed_layer_conserves_mass(4, 3e-4); }

// The compact coupling's divergence telescopes over its faces as the
// central one does over node pairs: the same balance, to the same bound.
TEST(FluidCoupling, CompactCouplingConservesFluidMass) { check_sealed_layer_conserves_mass(1, 5e-9, "compact"); }

// Sub-cycling (n_f = 4): between two fluid steps each grain gets exactly the
// pressure force of the last fluid step, found by its id however the grains
// were re-sorted and moved since; the next fluid step computes them afresh.
TEST(FluidCoupling, SubcycledForcesAreHeldByGrainId) {
    nlohmann::json j = small_scene(0.3);
    // The held pressure forces alone: the grains' drag reads each step's
    // velocities and is not held (FluidGrainDrag.SubCycledItDragsThePresentVelocity).
    j["fluid"] = test::fluid_form("central");
    j["fluid"].update({{"k_c", 1e-8}, {"n_f", 4}, {"p_initial", 0.0}});
    j["load"]["p_inj"] = 0.5e-3;
    World world = prepared(j);
    world.run(40);  // the injection front builds a gradient
    PoreFluid* fluid = world.mutable_pore_fluid();
    ASSERT_NE(fluid, nullptr);
    Grains g = world.grains();
    TopWall wall = world.top_wall();
    const double l = world.scene().box_length();
    auto forces_by_id = [&](long step) {
        std::fill(g.fx.begin(), g.fx.end(), 0.0);
        std::fill(g.fz.begin(), g.fz.end(), 0.0);
        fluid->apply(g, wall, world.loads(), l, world.dt(), step);
        fluid->add_grain_forces(g, 0, g.n_interior);
        std::vector<std::pair<double, double>> by_id(g.size());
        for (int i = 0; i < g.n_interior; ++i) by_id[g.id[i]] = {g.fx[i], g.fz[i]};
        return by_id;
    };
    const auto fresh = forces_by_id(400);  // 400 % n_f == 0: a fluid step
    double largest = 0;
    for (const auto& [fx, fz] : fresh) largest = std::max(largest, std::hypot(fx, fz));
    EXPECT_GT(largest, 0.0);

    std::vector<std::int32_t> reversed(g.n_interior);
    for (int i = 0; i < g.n_interior; ++i) reversed[i] = g.n_interior - 1 - i;
    g.permute_prefix(reversed);
    for (int i = 0; i < g.n_interior; ++i) g.x[i] += 0.3;  // off the positions of the fluid step
    EXPECT_EQ(forces_by_id(401), fresh);
    EXPECT_EQ(forces_by_id(403), fresh);
    EXPECT_NE(forces_by_id(404), fresh);  // the next fluid step: new positions, new pressure
}

// Export, restore into a new world, and continue: bit-identical, in either
// form of the coupling (the compact one's face solids are not state: they
// are taken again at the next fluid step before a force uses them).
class FluidRestore : public ::testing::TestWithParam<const char*> {};

TEST_P(FluidRestore, IsExact) {
    nlohmann::json j = small_scene(0.4);
    // central and compact_rows: the two couplings on wall rows; validated: the
    // compact coupling on cells with the drag, sub-cycled (from the grains alone).
    j["fluid"] = test::fluid_form(GetParam());
    j["fluid"].update({{"k_c", 1e-8}, {"n_f", 3}});
    j["load"]["p_inj"] = 0.3e-3;
    const Scene scene = parse_scene(j.dump());
    World a = prepare_layer(scene);
    a.run(101);
    World b(scene, a.export_state());
    EXPECT_EQ(a.state_hash(), b.state_hash());
    a.run(200);
    b.run(200);
    EXPECT_EQ(a.state_hash(), b.state_hash());
    EXPECT_EQ(a.export_state().fluid.pressure, b.export_state().fluid.pressure);
}

INSTANTIATE_TEST_SUITE_P(BothForms, FluidRestore, ::testing::Values("central", "compact_rows", "validated"));

TEST(FluidCoupling, ExtremesStayFinite) {
    // P_inj approaching sigma_n, and k_c over six decades.
    const double k_values[] = {1e-12, 1e-10, 1e-8, 1e-6};
    for (double k_c : k_values) {
        nlohmann::json j = small_scene(0.2);
        j["load"]["p_inj"] = 0.999e-3;
        j["fluid"] = {{"k_c", k_c}, {"p_initial", 0.5e-3}};
        World world = prepared(j);
        world.run(sanitizer_build() ? 200 : 1500);
        const FluidReadings o = observe_fluid(*world.pore_fluid());
        EXPECT_TRUE(std::isfinite(o.mean_pressure)) << "k_c " << k_c;
        EXPECT_TRUE(std::isfinite(o.diffusion_time)) << "k_c " << k_c;
        EXPECT_TRUE(std::isfinite(world.top_wall().z)) << "k_c " << k_c;
        for (double p : world.pore_fluid()->state().pressure) ASSERT_TRUE(std::isfinite(p));
    }
}

TEST(FluidCoupling, PressureAboveSigmaNIsRefusedUnlessAllowed) {
    nlohmann::json j = small_scene(0.2);
    j["load"]["p_inj"] = 1.2e-3;
    j["fluid"] = nlohmann::json::object();
    try {
        parse_scene(j.dump());
        FAIL() << "P_inj > sigma_n accepted";
    } catch (const SceneError& e) {
        EXPECT_EQ(e.key(), "load.p_inj");
        EXPECT_NE(std::string(e.what()).find("allow_opening"), std::string::npos) << e.what();
    }
    j["fluid"]["allow_opening"] = true;
    EXPECT_NO_THROW(parse_scene(j.dump()));
}

TEST(FluidCoupling, ExplicitSceneAboveItsLimitIsRefused) {
    nlohmann::json j = small_scene(0.2);
    j["fluid"] = {{"solver", "explicit"}, {"k_c", 1e-3}, {"coupling", "central"}};
    try {
        parse_scene(j.dump());
        FAIL() << "unstable explicit scene accepted";
    } catch (const SceneError& e) {
        EXPECT_EQ(e.key(), "fluid.solver");
        EXPECT_NE(std::string(e.what()).find("stability limit"), std::string::npos) << e.what();
    }
    j["fluid"]["k_c"] = 5e-9;
    EXPECT_NO_THROW(parse_scene(j.dump()));
    // On cells the first cell also drains through the half cell below it: the
    // limit is 2/3 of the wall rows' at the same spacing (within the 1.25
    // steps of the search).
    const double rows = test::largest_accepted_k_c(j);
    j["fluid"]["coupling"] = "compact";
    j["fluid"]["grid"] = "cells";  // (the drag does not enter the limit)
    const double cells = test::largest_accepted_k_c(j);
    EXPECT_GE(cells / rows, (2.0 / 3.0) / 1.25);
    EXPECT_LE(cells / rows, (2.0 / 3.0) * 1.25);
}

TEST(FluidCoupling, SceneRoundTripAndSiConversion) {
    nlohmann::json j = small_scene(0.2);
    j["fluid"] = {{"k_c", 2e-9}, {"permeability", "reference_printed"}, {"n_f", 2}};
    const Scene a = parse_scene(j.dump());
    const Scene b = parse_scene(scene_to_json(a));
    EXPECT_EQ(scene_to_json(a), scene_to_json(b));
    // SI: the reference fluid gives A = t0/(beta·eta) ≈ 3.7e6 and B = 1/(beta·E) = 0.1.
    nlohmann::json si = {{"units", {{"system", "SI"}}},
                         {"grains", {{"interior", 300}}},
                         {"load", {{"sigma_n", 1e7}, {"p_inj", 2e6}}},
                         {"fluid", {{"beta", 1e-9}, {"eta", 1e-3}, {"k_c", 5e-13}}}};
    const Scene s = parse_scene(si.dump());
    ASSERT_TRUE(s.fluid);
    EXPECT_NEAR(1.0 / s.fluid->beta, 0.1, 1e-12);
    EXPECT_NEAR(1.0 / (s.fluid->beta * s.fluid->eta) / 3.7185e6, 1.0, 1e-3);
    EXPECT_NEAR(s.fluid->k_c, 5e-9, 1e-20);
    EXPECT_NEAR(s.fluid->p_initial, 2e-4, 1e-15);  // defaults to load.p_inj
}

}  // namespace
}  // namespace gouge
