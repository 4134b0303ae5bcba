// Periodicity in x: a pair touching across x = 0 must feel exactly the forces
// of the same pair in the middle of the box, whether its coordinates are
// wrapped into [0, l) (after a rebuild), run past the boundary (between
// rebuilds), or belong to a top-wall grain (placed in [0, 2l)).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/grains/contacts.h"
#include "core/grains/neighbours.h"
#include "test_support.h"

namespace gouge {
namespace {

constexpr double kBox = 12.3456;
const ContactLaw kLaw{1.0, 0.5, 0.5, 0.5};

struct Forces {
    double fx[2], fz[2], torque[2];  // by permanent id
};

// Grain 0 (d = 1.1) at x0, grain 1 (d = 0.9, a top-wall grain if `wall`) at
// x0 + 0.6, 0.75 higher: overlap 0.04. `shift1` is added to grain 1's x after
// the build, as a drift past the boundary would. Three force evaluations with
// the positions held build up tangential history from the relative velocity
// and spins.
Forces evaluate(double x0, double shift1, bool wall) {
    Grains g;
    g.add(GrainKind::interior, 1.1, x0, 5.0);
    g.add(wall ? GrainKind::top_wall : GrainKind::interior, 0.9, x0 + 0.6, 5.75);
    g.vx[0] = 1e-3, g.vz[0] = -2e-3, g.omega[0] = 3e-3;
    g.vx[1] = -5e-4, g.vz[1] = 1e-3, g.omega[1] = wall ? 0.0 : -1e-3;
    NeighbourBuilder builder(kBox, 0.2, 1.2);
    NeighbourList list;
    builder.rebuild(g, list, kLaw);
    EXPECT_EQ(list.pairs(), 1) << "the pair must be listed across the boundary";
    g.x[test::index_of_id(g, 1)] += shift1;
    for (int k = 0; k < 3; ++k) compute_contact_forces(g, list, kLaw, kBox, 0.05);
    Forces f;
    for (int id = 0; id < 2; ++id) {
        const int i = test::index_of_id(g, id);
        f.fx[id] = g.fx[i], f.fz[id] = g.fz[i], f.torque[id] = g.torque[i];
    }
    return f;
}

// Absolute 1e-14: the wrapped separation differs from the middle one by a few
// rounding steps of coordinates of size l (ulp(12.3) = 1.8e-15) and k_n = 1,
// so forces of size 0.04 may differ by ~1e-14 at most; a missed or doubled
// image, or a wrong sign, would differ by the whole force.
void expect_same(const Forces& a, const Forces& b, const std::string& what) {
    double worst = 0.0;
    for (int id = 0; id < 2; ++id) {
        EXPECT_NEAR(a.fx[id], b.fx[id], 1e-14) << what << " grain " << id;
        EXPECT_NEAR(a.fz[id], b.fz[id], 1e-14) << what << " grain " << id;
        EXPECT_NEAR(a.torque[id], b.torque[id], 1e-14) << what << " grain " << id;
        worst = std::max({worst, std::abs(a.fx[id] - b.fx[id]), std::abs(a.fz[id] - b.fz[id]),
                          std::abs(a.torque[id] - b.torque[id])});
    }
    test::report((what + ", max |difference|").c_str(), worst, 1e-14);
}

TEST(PeriodicWrap, PairAcrossZeroFeelsTheSameForces) {
    const Forces middle = evaluate(0.5 * kBox, 0.0, false);
    ASSERT_GT(std::abs(middle.fz[0]), 0.03);  // really in contact: ~k_n·0.04
    ASSERT_GT(std::abs(middle.fx[0]), 1e-4);  // with a tangential part
    expect_same(middle, evaluate(kBox - 0.3, 0.0, false), "wrapped into [0, l)");
    expect_same(middle, evaluate(kBox - 0.3, kBox, false), "unwrapped past l");
    expect_same(middle, evaluate(kBox - 0.3, -kBox, false), "partner wrapped below 0");
}

TEST(PeriodicWrap, WallGrainAcrossZeroFeelsTheSameForces) {
    const Forces middle = evaluate(0.5 * kBox, 0.0, true);
    ASSERT_GT(std::abs(middle.fz[0]), 0.03);
    // Top-wall grains are placed at the wall's x modulo l plus their offset,
    // so they sit anywhere in [0, 2l).
    expect_same(middle, evaluate(kBox - 0.3, 0.0, true), "wall grain wrapped");
    expect_same(middle, evaluate(kBox - 0.3, kBox, true), "wall grain in [l, 2l)");
}

TEST(PeriodicWrap, ShortestImage) {
    const double l = kBox, inv = 1.0 / l;
    // Separations beyond half a box map to the nearer image.
    EXPECT_NEAR(periodic_dx(l - 0.3, l, inv), -0.3, 1e-14);
    EXPECT_NEAR(periodic_dx(-(l - 0.3), l, inv), 0.3, 1e-14);
    EXPECT_NEAR(periodic_dx(2 * l + 0.2, l, inv), 0.2, 1e-14);
    EXPECT_EQ(periodic_dx(0.4, l, inv), 0.4);
}

}  // namespace
}  // namespace gouge
