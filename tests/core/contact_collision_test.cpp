// Head-on collisions in a real World against the closed form of the linear
// spring-dashpot with the no-attraction cutoff (docs/contact-law.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "core/world.h"
#include "test_support.h"

namespace gouge {
namespace {

struct ClosedForm {
    double contact_time;
    double restitution;
};

// The force k·delta + c·delta' vanishes at wd·t* = pi − atan(2ζ·sqrt(1−ζ²)/(1−2ζ²));
// atan2 keeps the right branch for every ζ < 1. e = −delta'(t*)/v0.
ClosedForm closed_form(double gamma_n, double k_n, double m_ij) {
    const double zeta = 0.5 * gamma_n;
    const double w0 = std::sqrt(k_n / m_ij);
    const double root = std::sqrt(1.0 - zeta * zeta);
    const double t_star = binary_contact_time(k_n, gamma_n, m_ij);  // checked against the collisions below
    const double phase = t_star * w0 * root;
    const double decay = std::exp(-zeta * w0 * t_star);
    const double rate = decay * (std::cos(phase) - zeta / root * std::sin(phase));  // delta'/v0
    return {t_star, -rate};
}

struct Measured {
    double contact_time;
    double restitution;
};

// Two grains of diameter 1 approach along x at relative speed v0, far from
// any wall (a World with no wall grains; the held top wall has no grains).
// With `onto_wall`, the moving grain hits a fixed bottom-wall grain instead.
// Contact start and end are interpolated between steps: start where the
// overlap crosses zero (free flight, so linear is exact), end where the
// unclamped force k·delta − c·v_n crosses zero.
// `onset_phase` in [0, 1) places the first touch that far into a step.
Measured collide(double gamma_n, double steps_per_contact, bool onto_wall, double onset_phase) {
    Scene scene = parse_scene(R"({"grains": {"interior": 400}})");  // only sizes the box
    scene.contact.gamma_n = gamma_n;
    const double k_n = scene.contact.k_n;
    const double m_ij = onto_wall ? 1.0 : 0.5;  // wall pairs use the grain's own mass
    const ClosedForm exact = closed_form(gamma_n, k_n, m_ij);
    scene.integration.c_dt =
        exact.contact_time / steps_per_contact / std::sqrt(scene.m_min() / k_n);
    EXPECT_LT(scene.integration.c_dt, scene.c_dt_limit());

    const double l = scene.box_length();
    const double v0 = 0.01, gap = v0 * scene.dt() * (20.0 + onset_phase);
    const double x_left = 0.5 * l - 0.5 * (1.0 + gap);
    Grains g;
    g.add(GrainKind::interior, 1.0, x_left, 5.0);
    g.add(onto_wall ? GrainKind::bottom_wall : GrainKind::interior, 1.0, x_left + 1.0 + gap, 5.0);
    g.vx[0] = onto_wall ? v0 : 0.5 * v0;
    if (!onto_wall) g.vx[1] = -0.5 * v0;
    World world(scene, std::move(g), TopWall{});
    world.hold_top_wall(true);
    const double damping = gamma_n * std::sqrt(k_n * m_ij);

    auto sample = [&](double& overlap, double& force, double& approach) {
        const Grains& s = world.grains();
        const int a = test::index_of_id(s, 0), b = test::index_of_id(s, 1);
        overlap = 1.0 - (s.x[b] - s.x[a]);
        approach = s.vx[b] - s.vx[a];  // v_n: negative while approaching
        force = k_n * overlap - damping * approach;
    };
    double overlap, force, v_n;
    sample(overlap, force, v_n);
    double t_start = -1, t_end = -1;
    const long steps = static_cast<long>(2.0 * (gap / v0 + exact.contact_time) / world.dt());
    for (long k = 0; k < steps; ++k) {
        const double t0 = world.time(), o0 = overlap, f0 = force;
        world.step();
        sample(overlap, force, v_n);
        const double t1 = world.time();
        if (t_start < 0 && o0 <= 0 && overlap > 0)
            t_start = t0 + (t1 - t0) * (-o0) / (overlap - o0);
        if (t_start >= 0 && t_end < 0 && f0 > 0 && force <= 0)
            t_end = t0 + (t1 - t0) * f0 / (f0 - force);
    }
    EXPECT_GT(t_start, 0);
    EXPECT_GT(t_end, t_start);
    EXPECT_LT(overlap, 0) << "the grains must have separated by the end of the run";
    return {t_end - t_start, v_n / v0};
}

struct PhaseSweep {
    double e_mean, t_mean;    // mean relative errors over the onset phases
    double e_worst, t_worst;  // largest |relative error|
};

// The first touch falls anywhere inside a step in a packing, so every check
// sweeps the onset phase over a step.
PhaseSweep sweep(double gamma_n, double steps_per_contact, bool onto_wall) {
    const ClosedForm exact = closed_form(gamma_n, 1.0, onto_wall ? 1.0 : 0.5);
    const int phases = 20;
    PhaseSweep r{0, 0, 0, 0};
    for (int p = 0; p < phases; ++p) {
        const Measured m = collide(gamma_n, steps_per_contact, onto_wall, (p + 0.5) / phases);
        const double e_error = m.restitution / exact.restitution - 1.0;
        const double t_error = m.contact_time / exact.contact_time - 1.0;
        r.e_mean += e_error / phases;
        r.t_mean += t_error / phases;
        r.e_worst = std::max(r.e_worst, std::abs(e_error));
        r.t_worst = std::max(r.t_worst, std::abs(t_error));
    }
    return r;
}

void check_against_closed_form(double gamma_n, bool onto_wall) {
    const PhaseSweep r = sweep(gamma_n, 50.0, onto_wall);
    const std::string tag = std::string(onto_wall ? "wall" : "pair") +
                            " gamma_n=" + std::to_string(gamma_n).substr(0, 3);
    // Velocity Verlet with the dashpot fed the half-step velocity is first
    // order in dt for a damped contact: its systematic error is a fraction of
    // ζ·w0·dt (2% at gamma_n = 0.8, dt = t*/50), so the phase-averaged values
    // must be within 2% (e) and 1.5% (t*).
    test::report((tag + " e, mean rel. error").c_str(), std::abs(r.e_mean), 0.02);
    test::report((tag + " t*, mean rel. error").c_str(), std::abs(r.t_mean), 0.015);
    EXPECT_LT(std::abs(r.e_mean), 0.02);
    EXPECT_LT(std::abs(r.t_mean), 0.015);
    // The damping force jumps to c·v0 at the first touch; where inside a step
    // that happens shifts the impulse by up to c·v0·dt/2, i.e. e by up to
    // ζ·w0·dt (2.5% for gamma_n = 0.8, 0.6% for 0.2), on top of the 1%
    // systematic part. t* is set by the smooth end of the contact and hardly
    // depends on the phase: the 1.5% bound holds for every phase.
    const double w0_dt = M_PI / 50.0;  // w0·t* < pi
    const double e_bound = 0.5 * gamma_n * w0_dt + 0.01;
    test::report((tag + " e, worst phase rel. error").c_str(), r.e_worst, e_bound);
    test::report((tag + " t*, worst phase rel. error").c_str(), r.t_worst, 0.015);
    EXPECT_LT(r.e_worst, e_bound);
    EXPECT_LT(r.t_worst, 0.015);
}

TEST(ContactCollision, ClosedFormMatchesDocumentedTable) {
    // docs/contact-law.md quotes these rounded to the digits shown; the table
    // must stay true (half a unit of its last digit).
    struct Row {
        double gamma_n, e, textbook_e, w0_t;
    };
    const double log_e = std::log(0.7);
    const double benchmark_gamma = -2 * log_e / std::sqrt(M_PI * M_PI + log_e * log_e);
    EXPECT_NEAR(benchmark_gamma, 0.2256, 5e-5);
    for (const Row& row : {Row{0.5, 0.506, 0.444, 2.72}, Row{benchmark_gamma, 0.718, 0.700, 2.93},
                           Row{0.2, 0.744, 0.729, 2.96}, Row{0.8, 0.364, 0.254, 2.53}}) {
        const ClosedForm c = closed_form(row.gamma_n, 1.0, 1.0);  // w0 = 1
        const double zeta = 0.5 * row.gamma_n;
        EXPECT_NEAR(c.restitution, row.e, 5e-4) << row.gamma_n;
        EXPECT_NEAR(c.contact_time, row.w0_t, 5e-3) << row.gamma_n;
        EXPECT_NEAR(std::exp(-M_PI * zeta / std::sqrt(1 - zeta * zeta)), row.textbook_e, 5e-4);
    }
    // Without damping the contact is half a period with e = 1.
    EXPECT_NEAR(closed_form(0.0, 1, 1).contact_time, M_PI, 1e-15);
    EXPECT_NEAR(closed_form(0.0, 1, 1).restitution, 1.0, 1e-15);
}

TEST(ContactCollision, LightDampingPair) { check_against_closed_form(0.2, false); }
TEST(ContactCollision, HeavyDampingPair) { check_against_closed_form(0.8, false); }
TEST(ContactCollision, LightDampingOntoWallGrain) { check_against_closed_form(0.2, true); }
TEST(ContactCollision, HeavyDampingOntoWallGrain) { check_against_closed_form(0.8, true); }

TEST(ContactCollision, ConvergesToClosedFormAtFirstOrder) {
    // The closed form is the dt -> 0 limit: the worst-phase restitution error
    // of the heavily damped pair must fall 4x from t*/50 to t*/200 (first
    // order); 3..5 leaves room for the phase sampling.
    const double coarse = sweep(0.8, 50.0, false).e_worst;
    const double fine = sweep(0.8, 200.0, false).e_worst;
    std::printf(
        "[ measured ] worst e error ratio t*/50 : t*/200 = %.3f (first order: 4, allowed 3..5)\n",
        coarse / fine);
    EXPECT_GT(coarse / fine, 3.0);
    EXPECT_LT(coarse / fine, 5.0);
}

TEST(ContactCollision, NoDampingIsElastic) {
    const Measured m = collide(0.0, 50.0, false, 0.5);
    // Without damping the force is continuous at both ends of the contact and
    // velocity Verlet is time-reversible: only the O((w·dt)²) ~ 4e-3 phase
    // error of the onset step is left, far below in the outgoing speed.
    test::report("gamma_n=0 |e - 1|", std::abs(m.restitution - 1.0), 1e-3);
    EXPECT_NEAR(m.restitution, 1.0, 1e-3);
    // Contact time of an undamped pair: pi/w0 with w0 = sqrt(2).
    EXPECT_NEAR(m.contact_time / (M_PI / std::sqrt(2.0)), 1.0, 0.015);
}

}  // namespace
}  // namespace gouge
