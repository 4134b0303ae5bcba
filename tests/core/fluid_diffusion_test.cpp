// Pressure diffusion on the fluid grid with prescribed, uniform porosity (no
// grains): a step of P_inj at the bottom, no flow at the top, against the 1D
// series solution
//   P(L,t)/P_inj = 1 − Σ_n 4(−1)^n/((2n+1)π) · exp(−(2n+1)²π²Dt/(4L²)),
// whose slowest time constant is 4L²/(π²D).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/fluid/fluid_solver.h"

namespace gouge {
namespace {

constexpr double kPhi = 0.4, kK = 1.0, kBeta = 1.0, kEta = 1.0;
constexpr double kLength = 8.0, kHeight = 40.0;
const double kD = kK / (kEta * kBeta * kPhi);
const double kTau = 4 * kHeight * kHeight / (M_PI * M_PI * kD);

double series_top(double t) {
    double sum = 0;
    for (int n = 0; n < 4000; ++n) {  // alternating: truncation below 4/(8001·pi) ≈ 2e-4
        const double m = 2 * n + 1;
        sum += (n % 2 ? -4.0 : 4.0) / (m * M_PI) *
               std::exp(-m * m * M_PI * M_PI * kD * t / (4 * kHeight * kHeight));
    }
    return 1.0 - sum;
}

FluidGrid grid() {
    FluidGrid g = FluidGrid::build(kLength, 0.0, kHeight, 2.0);
    g.nz = 41;  // dz = 1
    return g;
}

FluidCoefficients coefficients(const FluidGrid& g) {
    FluidCoefficients c;
    c.eta = kEta;
    for (int j = 0; j < g.nz; ++j)
        for (int i = 0; i < g.nx; ++i) {
            c.storage.push_back(g.node_area(j) * kBeta * kPhi);
            c.k.push_back(kK);
            c.q.push_back(0.0);
            c.s.push_back(0.0);
        }
    return c;
}

struct CurveError {
    double max_error;      // max |P_top − series| / P_inj over t in (0, 3τ]
    double tau_fit_error;  // relative error of the fitted late-time constant
    long steps = 0;
    long iterative_solves = 0;  // steps solved matrix-free (Jacobi or conjugate gradients)
    long factorisations = 0;    // steps solved by LDLT
};

CurveError run(FluidScheme scheme, double dt, bool direct_only = false) {
    const FluidGrid g = grid();
    const FluidCoefficients c = coefficients(g);
    FluidSolver solver;
    solver.set_direct_only(direct_only);
    std::vector<double> p(g.size(), 0.0);
    const double p_inj = 1.0;
    double worst = 0, t = 0;
    double t1 = 0, y1 = 0, t2 = 0, y2 = 0;
    const long steps = std::lround(3 * kTau / dt);
    for (long s = 1; s <= steps; ++s) {
        solver.step(g, c, scheme, true, p_inj, dt, p);
        t = s * dt;
        double top = 0;
        for (int i = 0; i < g.nx; ++i) top += p[g.index(i, g.nz - 1)] / g.nx;
        EXPECT_TRUE(std::isfinite(top));
        worst = std::max(worst, std::abs(top - series_top(t)));
        // Late-time constant from two points where one mode is left.
        if (t1 == 0 && t >= 1.0 * kTau) t1 = t, y1 = std::log(1 - top);
        if (t2 == 0 && t >= 2.5 * kTau) t2 = t, y2 = std::log(1 - top);
    }
    const double tau_fit = -(t2 - t1) / (y2 - y1);
    return {worst, std::abs(tau_fit / kTau - 1), steps, solver.iterative_solves(),
            solver.factorisations()};
}

// Tolerance: 2% of P_inj over the whole curve and 2% on the time constant
// (the discretisation errors are far smaller at these steps).
TEST(FluidDiffusion, ImplicitMatchesSeriesSolution) {
    const CurveError e = run(FluidScheme::implicit, kTau / 2000);
    std::printf("implicit dt = tau/2000: max error %.3g, time constant error %.3g\n", e.max_error,
                e.tau_fit_error);
    EXPECT_LT(e.max_error, 0.02);
    EXPECT_LT(e.tau_fit_error, 0.02);
}

TEST(FluidDiffusion, ImplicitDirectSolverMatchesSeriesSolution) {
    const CurveError e = run(FluidScheme::implicit, kTau / 500, true);
    std::printf("implicit (LDLT) dt = tau/500: max error %.3g, time constant error %.3g\n",
                e.max_error, e.tau_fit_error);
    EXPECT_LT(e.max_error, 0.02);
    EXPECT_LT(e.tau_fit_error, 0.02);
}

TEST(FluidDiffusion, ExplicitMatchesSeriesSolution) {
    const FluidGrid g = grid();
    const double limit = FluidSolver::explicit_limit(g, coefficients(g), true);
    // The limit is c/ΣT = beta·phi/(k·(2/dx² + 2/dz²)) for uniform coefficients.
    EXPECT_NEAR(limit, kBeta * kPhi * kEta / (kK * (2 / (g.dx() * g.dx()) + 2.0)), 1e-12);
    const CurveError e = run(FluidScheme::explicit_euler, 0.5 * limit);
    std::printf("explicit dt = limit/2: max error %.3g, time constant error %.3g\n", e.max_error,
                e.tau_fit_error);
    EXPECT_LT(e.max_error, 0.02);
    EXPECT_LT(e.tau_fit_error, 0.02);
}

TEST(FluidDiffusion, ExplicitAboveItsLimitIsRefused) {
    const FluidGrid g = grid();
    const FluidCoefficients c = coefficients(g);
    const double limit = FluidSolver::explicit_limit(g, c, true);
    FluidSolver solver;
    std::vector<double> p(g.size(), 0.0);
    try {
        solver.step(g, c, FluidScheme::explicit_euler, true, 1.0, 1.01 * limit, p);
        FAIL() << "explicit step above the limit was accepted";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("stability limit"), std::string::npos);
    }
}

// Backward Euler at 100× the explicit limit (here ~tau/1600·100 = tau/16): stays
// bounded and monotone; its first-order time error is reported and held below 5%.
TEST(FluidDiffusion, ImplicitIsStableFarAboveTheExplicitLimit) {
    const FluidGrid g = grid();
    const double dt = 100 * FluidSolver::explicit_limit(g, coefficients(g), true);
    const CurveError e = run(FluidScheme::implicit, dt, true);
    std::printf(
        "implicit dt = 100 x explicit limit (tau/%.0f): max error %.3g, time constant error %.3g\n",
        kTau / dt, e.max_error, e.tau_fit_error);
    EXPECT_LT(e.max_error, 0.05);
    EXPECT_LT(e.tau_fit_error, 0.05);
}

// Five times the explicit limit: the dominance rho = 5/6 is past the Jacobi
// threshold (0.5), so every step is solved by conjugate gradients (checked),
// and the curve meets the same 2% as the other solvers.
TEST(FluidDiffusion, ConjugateGradientsMatchSeriesSolution) {
    const FluidGrid g = grid();
    const double dt = 5 * FluidSolver::explicit_limit(g, coefficients(g), true);
    const CurveError e = run(FluidScheme::implicit, dt);
    std::printf("implicit (CG) dt = tau/%.0f: max error %.3g, time constant error %.3g, %ld of %ld steps by CG\n",
                kTau / dt, e.max_error, e.tau_fit_error, e.iterative_solves, e.steps);
    EXPECT_EQ(e.iterative_solves, e.steps);
    EXPECT_EQ(e.factorisations, 0);
    EXPECT_LT(e.max_error, 0.02);
    EXPECT_LT(e.tau_fit_error, 0.02);
}

// Step by step against the direct solve from the same pressure, on a
// non-uniform permeability (a factor 10 between neighbouring columns) at 20×
// the explicit limit (rho ≈ 0.95). The iteration stops on the proven bound
// |error| ≤ 1e-5·max|b| and |b| ≤ (1 + rho)·max|increment|, so it is held to
// 1e-4 of the step's largest increment (5× that bound: the mass shift after
// the iteration may move the error by as much again).
TEST(FluidDiffusion, ConjugateGradientsAgreeWithTheDirectSolveStepByStep) {
    const FluidGrid g = grid();
    FluidCoefficients c = coefficients(g);
    for (int j = 0; j < g.nz; ++j)
        for (int i = 0; i < g.nx; i += 2) c.k[g.index(i, j)] = 10 * kK;
    const double dt = 20 * FluidSolver::explicit_limit(g, c, true);
    FluidSolver iterative, direct;
    direct.set_direct_only(true);
    std::vector<double> p(g.size(), 0.0);
    double worst = 0;
    for (int s = 0; s < 40; ++s) {
        std::vector<double> by_cg = p, by_ldlt = p;
        iterative.step(g, c, FluidScheme::implicit, true, 1.0, dt, by_cg);
        direct.step(g, c, FluidScheme::implicit, true, 1.0, dt, by_ldlt);
        double increment = 0, error = 0;
        for (int k = 0; k < g.size(); ++k) {
            increment = std::max(increment, std::abs(by_ldlt[k] - p[k]));
            error = std::max(error, std::abs(by_cg[k] - by_ldlt[k]));
        }
        ASSERT_LE(error, 1e-4 * increment) << "step " << s;
        worst = std::max(worst, error / increment);
        p = by_ldlt;
    }
    std::printf("CG against LDLT at 20x the explicit limit: worst error %.3g of the increment, %ld CG solves, "
                "%ld iterations\n", worst, iterative.iterative_solves(), iterative.sweeps());
    EXPECT_EQ(iterative.iterative_solves(), 40);
    EXPECT_EQ(iterative.factorisations(), 0);
}

}  // namespace
}  // namespace gouge
