// The maximum principle of backward Euler: with no sources, an implicit step
// of the pressure equation (an M-matrix: storage/dt plus a Laplacian) cannot
// take any node outside the range of the initial field and the boundary
// value. Checked over twelve decades of permeability at a fixed step, so
// dt/t_diff runs from 1e-9 (Jacobi sweeps) through conjugate gradients to far
// above one, and with the direct solver everywhere, from a rough initial
// field and a boundary both above and below it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/fluid/fluid_solver.h"
#include "test_support.h"

namespace gouge {
namespace {

FluidGrid grid() {
    FluidGrid g = FluidGrid::build(8.0, 0.0, 20.0, 2.0);
    g.nz = 21;
    return g;
}

FluidCoefficients coefficients(const FluidGrid& g, double k) {
    FluidCoefficients c;
    c.eta = 1.0;
    for (int j = 0; j < g.nz; ++j)
        for (int i = 0; i < g.nx; ++i) {
            c.storage.push_back(g.node_area(j) * 1.0 * 0.4);
            c.k.push_back(k * (1.0 + 0.5 * std::sin(1.7 * i + 0.3 * j)));  // uneven, within 3x
            c.q.push_back(0.0);
            c.s.push_back(0.0);
        }
    return c;
}

// The largest excursion outside [lo, hi] over five steps, relative to hi − lo
// (negative: how close the field came to a bound from inside).
double worst_excursion(double k, double p_bottom, bool direct_only, long& iterative) {
    const FluidGrid g = grid();
    const FluidCoefficients c = coefficients(g, k);
    FluidSolver solver;
    solver.set_direct_only(direct_only);
    std::vector<double> p(g.size());
    for (int n = 0; n < g.size(); ++n) p[n] = 0.25 + 0.25 * std::sin(12.9898 * n);  // in [0, 0.5]
    const auto [lo_it, hi_it] = std::minmax_element(p.begin(), p.end());
    const double lo = std::min(*lo_it, p_bottom), hi = std::max(*hi_it, p_bottom);
    double worst = -1.0;
    for (int s = 0; s < 5; ++s) {
        solver.step(g, c, FluidScheme::implicit, true, p_bottom, 1.0, p);
        for (double v : p) {
            EXPECT_TRUE(std::isfinite(v));
            worst = std::max({worst, (lo - v) / (hi - lo), (v - hi) / (hi - lo)});
        }
    }
    iterative = solver.iterative_solves();
    return worst;
}

// Tolerances: the direct solve is exact but for rounding (1e-12 of the
// range); the matrix-free solves stop when their error bound is 1e-5 of the
// step's increment, which is at most the range.
TEST(FluidMaximumPrinciple, ImplicitStepsStayInsideTheRangeOverTwelveDecadesOfPermeability) {
    long iterative_steps = 0;
    for (int decade = -8; decade <= 3; ++decade) {
        const double k = std::pow(10.0, decade);
        for (double p_bottom : {1.0, -0.5}) {
            long iterative = 0;
            const double sweeps = worst_excursion(k, p_bottom, false, iterative);
            long none = 0;
            const double direct = worst_excursion(k, p_bottom, true, none);
            char what[96];
            std::snprintf(what, sizeof what, "k = 1e%+d, P_bottom %+.1f: iterative (%ld of 5)", decade,
                          p_bottom, iterative);
            test::report(what, sweeps, 1e-5);
            EXPECT_LE(sweeps, 1e-5) << what;
            EXPECT_LE(direct, 1e-12) << "direct, k = 1e" << decade;
            iterative_steps += iterative;
        }
    }
    EXPECT_GT(iterative_steps, 0) << "the matrix-free solvers were exercised";
}

}  // namespace
}  // namespace gouge
