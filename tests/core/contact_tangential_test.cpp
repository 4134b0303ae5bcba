// Tangential spring and Coulomb cap of the contact law, through the real
// neighbour list and force routine. Grain B (interior) presses on grain A
// (a bottom-wall grain) with a fixed overlap; a tangential displacement is
// imposed gradually as a contact-point velocity while the positions are held,
// so the normal force stays exactly k_n·delta and the spring is the only
// thing that changes.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/grains/contacts.h"
#include "core/grains/neighbours.h"
#include "test_support.h"

namespace gouge {
namespace {

constexpr double kBox = 20.0;
constexpr double kOverlap = 1e-3;
// Relative 1e-12: the spring is a running sum of a few hundred v·dt terms
// (rounding ~1e-16 each) and the cap is one product; both are far below it.
constexpr double kExact = 1e-12;

class Pressed {
  public:
    // The normal n from A to B makes `angle` with the z axis; the slip
    // direction u = (cos, −sin) is perpendicular to it.
    Pressed(double angle, double mu_g) : builder_(kBox, 0.2, 1.2) {
        law_ = ContactLaw{1.0, 0.5, 0.5, mu_g};
        nx_ = std::sin(angle);
        nz_ = std::cos(angle);
        ux_ = nz_;
        uz_ = -nx_;
        grains_.add(GrainKind::interior, 1.0, 10.0 + (1.0 - kOverlap) * nx_,
                    2.0 + (1.0 - kOverlap) * nz_);
        grains_.add(GrainKind::bottom_wall, 1.0, 10.0, 2.0);
        builder_.rebuild(grains_, list_, law_);
        EXPECT_EQ(list_.pairs(), 1);
    }

    // One step of `dt` with B's centre moving at `slip_speed` along u and
    // spinning at `omega` (positions held).
    void step(double slip_speed, double omega, double dt) {
        grains_.vx[0] = slip_speed * ux_;
        grains_.vz[0] = slip_speed * uz_;
        grains_.omega[0] = omega;
        compute_contact_forces(grains_, list_, law_, kBox, dt);
    }

    double normal_force() const { return grains_.fx[0] * nx_ + grains_.fz[0] * nz_; }
    double slip_force() const { return grains_.fx[0] * ux_ + grains_.fz[0] * uz_; }
    const Grains& grains() const { return grains_; }
    const ContactLaw& law() const { return law_; }

  private:
    Grains grains_;
    NeighbourList list_;
    NeighbourBuilder builder_;
    ContactLaw law_;
    double nx_, nz_, ux_, uz_;
};

TEST(ContactTangential, SpringBelowCapThenCoulombSliding) {
    for (double angle : {0.0, 0.5236}) {
        Pressed c(angle, 0.5);
        const double dt = 0.01, speed = 1e-3;  // 1e-5 of displacement per step
        c.step(0.0, 0.0, dt);
        const double f_n = c.normal_force();
        ASSERT_NEAR(f_n, c.law().k_n * kOverlap, kExact * f_n);
        const double cap = c.law().mu_g * f_n;
        const double x_cap = cap / c.law().k_t;  // 1e-3: reached after 100 steps
        double displacement = 0.0, worst_spring = 0.0, worst_cap = 0.0;
        int slid = 0;
        for (int k = 0; k < 200; ++k) {
            c.step(speed, 0.0, dt);
            displacement += speed * dt;
            const double f_t = c.slip_force();
            // The normal force must not notice the tangential spring.
            EXPECT_NEAR(c.normal_force(), f_n, kExact * f_n);
            if (displacement < x_cap * (1 - 1e-9)) {
                // Below the cap the spring holds: F_t = −k_t·X, no slip.
                const double expected = -c.law().k_t * displacement;
                worst_spring = std::max(worst_spring, std::abs(f_t / expected - 1.0));
                EXPECT_NEAR(f_t, expected, kExact * std::abs(expected)) << "step " << k;
            } else if (displacement > x_cap * (1 + 1e-9)) {
                ++slid;
                worst_cap = std::max(worst_cap, std::abs(-f_t / cap - 1.0));
                EXPECT_NEAR(f_t, -cap, kExact * cap) << "step " << k;
            }
        }
        EXPECT_GT(slid, 90);
        test::report("spring below cap, rel. error", worst_spring, kExact);
        test::report("sliding force vs mu_g*F_n, rel. error", worst_cap, kExact);

        // Reversing after sliding unloads the spring from the cap: the spring
        // was reset to the cap length, so F_t = −cap + k_t·ΔX until +cap.
        double back = 0.0;
        for (int k = 0; k < 150; ++k) {
            c.step(-speed, 0.0, dt);
            back += speed * dt;
            const double expected = std::min(-cap + c.law().k_t * back, cap);
            EXPECT_NEAR(c.slip_force(), expected, kExact * cap) << "unloading step " << k;
        }
    }
}

TEST(ContactTangential, SpringHoldsAndReturnsWithoutSlip) {
    Pressed c(0.3, 0.5);
    const double dt = 0.01, speed = 1e-3;
    // Load to half the cap and back: the force must return to zero, which it
    // would not if any slip had happened on the way.
    for (int k = 0; k < 50; ++k) c.step(speed, 0.0, dt);
    const double half = c.slip_force();
    EXPECT_NEAR(half, -0.5 * c.law().mu_g * c.normal_force(), kExact * std::abs(half));
    for (int k = 0; k < 50; ++k) c.step(-speed, 0.0, dt);
    test::report("spring after load/unload, |F_t| / F_t(half cap)",
                 std::abs(c.slip_force()) / std::abs(half), kExact);
    EXPECT_NEAR(c.slip_force(), 0.0, kExact * std::abs(half));
}

TEST(ContactTangential, RotationEntersTheSpring) {
    const double dt = 0.01, speed = 1e-3;
    const double r = 0.5;
    // Spinning B at omega = speed/r moves its contact point like sliding at
    // `speed` (v_t contains −r·omega): the same spring must build up.
    Pressed sliding(0.2, 0.5), spinning(0.2, 0.5), rolling(0.2, 0.5);
    for (int k = 0; k < 60; ++k) {
        sliding.step(speed, 0.0, dt);
        spinning.step(0.0, speed / r, dt);
        rolling.step(speed, -speed / r, dt);  // rolling: the contact point does not move
    }
    const double f = sliding.slip_force();
    EXPECT_NEAR(spinning.slip_force(), f, kExact * std::abs(f));
    // Translation and rotation cancel exactly at the contact point of a rolling grain.
    EXPECT_NEAR(rolling.slip_force(), 0.0, kExact * std::abs(f));
    // Torque −r·F_t about B's centre: the moment of the tangential force
    // applied at the contact point, lever −r·n (z component of l × F).
    for (const Pressed* p : {&sliding, &spinning}) {
        const Grains& g = p->grains();
        const double nx = std::sin(0.2), nz = std::cos(0.2);
        const double moment = (-r * nx) * g.fz[0] - (-r * nz) * g.fx[0];
        EXPECT_NEAR(g.torque[0], moment, kExact * std::abs(f) * r);
        // Newton's third law: A receives the opposite force.
        EXPECT_EQ(g.fx[1], -g.fx[0]);
        EXPECT_EQ(g.fz[1], -g.fz[0]);
    }
}

TEST(ContactTangential, NoFrictionNoTangentialForce) {
    Pressed c(0.4, 0.0);
    for (int k = 0; k < 20; ++k) c.step(1e-3, 0.0, 0.01);
    // mu_g = 0: the cap is zero, so the contact force is purely normal.
    EXPECT_NEAR(c.slip_force(), 0.0,
                1e-15 * c.normal_force());  // n is rebuilt from rounded positions
    EXPECT_GT(c.normal_force(), 0.0);
}

}  // namespace
}  // namespace gouge
