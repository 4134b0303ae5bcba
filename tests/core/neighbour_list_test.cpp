// The Verlet list under shear: it must hold every touching pair at every
// step, and a rebuild must carry every contact's tangential spring over.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <utility>

#include "core/grains/contacts.h"
#include "core/parallel/thread_pool.h"
#include "core/observe.h"
#include "core/preparation/packing.h"
#include "test_support.h"

namespace gouge {
namespace {

using PairKey = std::pair<std::int32_t, std::int32_t>;  // (smaller id, larger id)

PairKey key_of(const Grains& g, int i, int j) { return std::minmax(g.id[i], g.id[j]); }

// Tangential springs of all listed pairs that carry one, by grain ids.
std::map<PairKey, double> springs_by_id(const Grains& g, const NeighbourList& list) {
    std::map<PairKey, double> springs;
    for (int i = 0; i < g.size(); ++i)
        for (int k = list.row_start[i]; k < list.row_start[i + 1]; ++k)
            if (list.shear[k] != 0.0) springs[key_of(g, i, list.partner[k])] = list.shear[k];
    return springs;
}

// A prepared layer sheared by tau = 0.5 sigma_n, above its static friction:
// it slides, so contacts form, break and slip continually.
World sliding_layer() {
    World world = prepare_layer(test::small_scene());
    Loads loads = world.loads();
    loads.tau = 0.5 * loads.sigma_n;
    world.set_loads(loads);
    return world;
}

TEST(NeighbourList, HoldsEveryTouchingPairWhileShearing) {
    World world = sliding_layer();
    const Grains& g = world.grains();
    const NeighbourList& list = world.neighbours();
    const double l = world.box_length(), inv_l = 1.0 / l;
    const long builds_before = list.builds;
    const long steps = test::sanitizer_build() ? 4000 : 20000;
    long touching_checked = 0, missing = 0;
    for (long step = 0; step < steps; step += 25) {
        world.run(25);
        // Brute force over all pairs except wall–wall (walls are rigid).
        for (int i = 0; i < g.size(); ++i)
            for (int j = i + 1; j < g.size(); ++j) {
                if (g.kind[i] != GrainKind::interior && g.kind[j] != GrainKind::interior) continue;
                const double dx = periodic_dx(g.x[i] - g.x[j], l, inv_l), dz = g.z[i] - g.z[j];
                const double reach = g.radius[i] + g.radius[j];
                if (dx * dx + dz * dz >= reach * reach) continue;
                ++touching_checked;
                const auto begin = list.partner.begin() + list.row_start[i];
                const auto end = list.partner.begin() + list.row_start[i + 1];
                if (std::find(begin, end, j) == end) {
                    ++missing;
                    ADD_FAILURE() << "touching pair (" << g.id[i] << ", " << g.id[j]
                                  << ") is not listed at step " << world.step_count();
                }
            }
        if (missing > 5) break;
    }
    // No tolerance: a listed pair is a yes/no fact.
    EXPECT_EQ(missing, 0);
    std::printf("[ measured ] %ld touching pairs checked, %ld missing, %ld rebuilds, slip %.2f d̄\n",
                touching_checked, missing, list.builds - builds_before, observe(world).slip);
    // Meaningful only if the layer really slid and the list was rebuilt often.
    EXPECT_GT(list.builds - builds_before, 10);
    EXPECT_GT(observe(world).slip, 1.0);
}

TEST(NeighbourList, ForcedRebuildKeepsEverySpring) {
    World world = sliding_layer();
    world.run(test::sanitizer_build() ? 2000 : 5000);
    WorldState state = world.export_state();
    const std::map<PairKey, double> before = springs_by_id(state.grains, state.neighbours);
    ASSERT_GT(before.size(), 100u) << "a sheared layer must have many loaded contacts";

    // Forces by id before the rebuild (dt = 0 leaves the springs as they are).
    Grains grains_before = state.grains;
    NeighbourList list_before = state.neighbours;
    const double l = world.box_length();
    compute_contact_forces(grains_before, list_before, world.law(), l, 0.0);

    // Shifting the whole layer by l/3 along the period changes no physics but
    // moves every grain to another cell, so the rebuild re-sorts nearly all of
    // them and must find every spring again by grain ids.
    for (int i = 0; i < state.grains.size(); ++i) state.grains.x[i] += l / 3;
    NeighbourBuilder builder(l, world.scene().integration.skin, world.scene().grains.d_max);
    builder.rebuild(state.grains, state.neighbours, world.law());
    const std::map<PairKey, double> after = springs_by_id(state.grains, state.neighbours);
    int moved = 0;
    for (int i = 0; i < state.grains.n_interior; ++i)
        moved += state.grains.id[i] != grains_before.id[i];
    std::printf("[ measured ] forced rebuild re-sorted %d of %d interior grains; %zu springs\n",
                moved, state.grains.n_interior, before.size());
    EXPECT_GT(moved, state.grains.n_interior / 2);
    // Every spring is carried over to its pair bit for bit, and none is invented.
    EXPECT_EQ(after.size(), before.size());
    for (const auto& [pair, spring] : before) {
        const auto it = after.find(pair);
        ASSERT_NE(it, after.end())
            << "spring of pair (" << pair.first << ", " << pair.second << ") lost";
        EXPECT_EQ(it->second, spring);
    }

    // The contact forces are the same up to rounding: the shifted coordinates
    // change each separation by ~ulp(l) = 3.6e-15, i.e. each contact force by
    // that times k_n = 1, and a grain sums a handful of contacts in a new
    // order. Absolute 1e-13 covers that; a lost or misassigned spring would
    // change a force by k_t·xi, ~1e-4 here.
    Grains& grains_after = state.grains;
    compute_contact_forces(grains_after, state.neighbours, world.law(), l, 0.0);
    double worst = 0.0, spring_force = 0.0;
    for (const auto& [pair, spring] : before)
        spring_force = std::max(spring_force, world.law().k_t * std::abs(spring));
    for (int i = 0; i < grains_before.size(); ++i) {
        const int j = test::index_of_id(grains_after, grains_before.id[i]);
        ASSERT_GE(j, 0);
        worst = std::max({worst, std::abs(grains_after.fx[j] - grains_before.fx[i]),
                          std::abs(grains_after.fz[j] - grains_before.fz[i]),
                          std::abs(grains_after.torque[j] - grains_before.torque[i])});
    }
    std::printf("[ measured ] largest spring force k_t·|xi| = %.2e\n", spring_force);
    test::report("forces after forced rebuild, max |difference|", worst, 1e-13);
    EXPECT_LT(worst, 1e-13);
}

TEST(NeighbourList, ParallelRebuildIsTheSerialOne) {
    // The rows searched on 2 and 3 threads and joined in row order must give
    // the serial list exactly: the same grain order, rows, partners, damping
    // and carried springs (a row's content does not depend on who finds it).
    World world = sliding_layer();
    world.run(test::sanitizer_build() ? 1000 : 3000);
    const WorldState state = world.export_state();
    const double l = world.box_length();
    for (int threads : {2, 3}) {
        Grains serial_grains = state.grains, parallel_grains = state.grains;
        NeighbourList serial_list = state.neighbours, parallel_list = state.neighbours;
        // Shifted by l/3 so that the rebuild re-sorts most grains and must
        // carry the springs across new indices.
        for (int i = 0; i < serial_grains.size(); ++i) {
            serial_grains.x[i] += l / 3;
            parallel_grains.x[i] += l / 3;
        }
        NeighbourBuilder a(l, world.scene().integration.skin, world.scene().grains.d_max);
        NeighbourBuilder b = a;
        ThreadPool pool(threads);
        a.rebuild(serial_grains, serial_list, world.law());
        b.rebuild(parallel_grains, parallel_list, world.law(), &pool);
        EXPECT_EQ(parallel_grains.id, serial_grains.id);
        EXPECT_EQ(parallel_list.row_start, serial_list.row_start);
        EXPECT_EQ(parallel_list.partner, serial_list.partner);
        EXPECT_EQ(parallel_list.damping, serial_list.damping);
        EXPECT_EQ(parallel_list.shear, serial_list.shear);
        EXPECT_EQ(parallel_list.owner, serial_list.owner);
        const long springs = std::count_if(serial_list.shear.begin(), serial_list.shear.end(),
                                           [](double xi) { return xi != 0.0; });
        std::printf("[ measured ] %d threads: %d pairs, %ld springs carried, lists equal\n", threads,
                    serial_list.pairs(), springs);
        EXPECT_GT(springs, 100) << "the layer must carry springs for the comparison to mean something";
    }
}

TEST(NeighbourList, BrokenContactForgetsItsSpring) {
    // Two grains in contact with a loaded spring, pulled apart: the spring must
    // be zero once they separate, so a later touch starts without history.
    const double l = 20.0;
    Grains g;
    g.add(GrainKind::interior, 1.0, 5.0, 5.0);
    g.add(GrainKind::interior, 1.0, 5.0, 5.99);
    NeighbourBuilder builder(l, 0.2, 1.2);
    NeighbourList list;
    const ContactLaw law{1.0, 0.5, 0.5, 0.5};
    builder.rebuild(g, list, law);
    ASSERT_EQ(list.pairs(), 1);
    g.vx[0] = 1e-3;
    compute_contact_forces(g, list, law, l, 0.1);
    EXPECT_NE(list.shear[0], 0.0);
    g.z[test::index_of_id(g, 1)] = 6.05;  // apart, still listed
    compute_contact_forces(g, list, law, l, 0.1);
    EXPECT_EQ(list.shear[0], 0.0);
    EXPECT_EQ(g.fx[0], 0.0);
}

}  // namespace
}  // namespace gouge

namespace gouge {
namespace {

// The list's transpose, which the contact pass gathers each grain's sum
// through: for every grain, exactly the pairs that list it as a partner, in
// ascending pair index (the order in which a loop over the rows meets them).
// Built from scratch here pair by pair and compared with the builder's.
TEST(NeighbourList, TransposeHoldsEveryListingPairInRowOrder) {
    World world = sliding_layer();
    world.run(test::sanitizer_build() ? 300 : 2000);
    const NeighbourList& list = world.neighbours();
    const int n = static_cast<int>(list.row_start.size()) - 1;
    std::vector<std::vector<std::int32_t>> expected(n);
    for (int i = 0; i < n; ++i)
        for (int k = list.row_start[i]; k < list.row_start[i + 1]; ++k) expected[list.partner[k]].push_back(k);
    ASSERT_EQ(static_cast<int>(list.incoming_start.size()), n + 1);
    ASSERT_EQ(list.incoming.size(), list.partner.size());
    int listed_twice = 0;
    for (int j = 0; j < n; ++j) {
        const std::vector<std::int32_t> got(list.incoming.begin() + list.incoming_start[j],
                                            list.incoming.begin() + list.incoming_start[j + 1]);
        ASSERT_EQ(got, expected[j]) << "grain " << j;
        listed_twice += got.size() > 1;
    }
    EXPECT_GT(listed_twice, n / 4) << "most grains must be listed by several rows for the order to be tested";
}

}  // namespace
}  // namespace gouge

namespace gouge {
namespace {

// The list a build gives, against the definition: row i holds every j > i,
// not both wall grains, closer than r_i + r_j + skin across the period, in
// ascending order, with the pair's damping. Checked pair by pair against all
// pairs, on a sliding layer shifted so that the re-sort moves most grains,
// and on hand-made layers one, two and three cells wide, where the cells
// around a grain wrap onto each other.
void expect_list_is_the_definition(const Grains& g, const NeighbourList& list, const ContactLaw& law,
                                   double l, double skin) {
    const double inv_l = 1.0 / l;
    const int n = g.size();
    ASSERT_EQ(static_cast<int>(list.row_start.size()), n + 1);
    long pairs = 0;
    for (int i = 0; i < n; ++i) {
        std::vector<std::int32_t> expected;
        std::vector<double> damping;
        for (int j = i + 1; j < n; ++j) {
            if (g.kind[i] != GrainKind::interior && g.kind[j] != GrainKind::interior) continue;
            const double dx = periodic_dx(g.x[i] - g.x[j], l, inv_l), dz = g.z[i] - g.z[j];
            const double reach = g.radius[i] + g.radius[j] + skin;
            if (dx * dx + dz * dz >= reach * reach) continue;
            expected.push_back(j);
            const double m_ij = g.kind[j] != GrainKind::interior ? g.mass[i]
                                                                : g.mass[i] * g.mass[j] / (g.mass[i] + g.mass[j]);
            damping.push_back(pair_damping(law, m_ij));
        }
        const std::vector<std::int32_t> got(list.partner.begin() + list.row_start[i],
                                            list.partner.begin() + list.row_start[i + 1]);
        ASSERT_EQ(got, expected) << "row " << i << " of " << n;
        const std::vector<double> got_damping(list.damping.begin() + list.row_start[i],
                                              list.damping.begin() + list.row_start[i + 1]);
        ASSERT_EQ(got_damping, damping) << "row " << i;
        pairs += static_cast<long>(expected.size());
    }
    EXPECT_EQ(pairs, list.pairs());
}

TEST(NeighbourList, BuildListsExactlyThePairsWithinReach) {
    World world = sliding_layer();
    world.run(test::sanitizer_build() ? 300 : 2000);
    WorldState state = world.export_state();
    const double l = world.box_length(), skin = world.scene().integration.skin;
    for (int i = 0; i < state.grains.size(); ++i) state.grains.x[i] += l / 3;
    NeighbourBuilder builder(l, skin, world.scene().grains.d_max);
    builder.rebuild(state.grains, state.neighbours, world.law());
    expect_list_is_the_definition(state.grains, state.neighbours, world.law(), l, skin);
    std::printf("[ measured ] sliding layer: %d grains, %d pairs, as defined\n", state.grains.size(),
                state.neighbours.pairs());
}

TEST(NeighbourList, BuildListsExactlyThePairsWithinReachOnNarrowLayers) {
    const ContactLaw law{1.0, 0.5, 0.5, 0.5};
    const double skin = 0.2, d_max = 1.2;  // cells of 1.4 d̄
    for (const double l : {1.3, 2.9, 4.3}) {  // 1, 2 and 3 cells across
        Grains g;
        std::uint64_t state = 12345;
        auto uniform = [&state] {
            state = state * 6364136223846793005ULL + 1442695040888963407ULL;
            return static_cast<double>(state >> 11) * 0x1.0p-53;
        };
        for (int k = 0; k < 40; ++k) g.add(GrainKind::interior, 0.8 + 0.4 * uniform(), l * uniform(), 1 + 6 * uniform());
        for (double x = 0.0; x < l; x += 0.5) g.add(GrainKind::bottom_wall, 1.0, x, 0.4);
        for (double x = 0.25; x < l; x += 0.5) g.add(GrainKind::top_wall, 1.0, x, 7.6);
        NeighbourBuilder builder(l, skin, d_max);
        NeighbourList list;
        builder.rebuild(g, list, law);
        expect_list_is_the_definition(g, list, law, l, skin);
        std::printf("[ measured ] l = %.1f: %d pairs, as defined\n", l, list.pairs());
        EXPECT_GT(list.pairs(), 40);
    }
}

}  // namespace
}  // namespace gouge
