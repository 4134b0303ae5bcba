// The step's first loop in one pass (start_step_columns, integrate.cpp) must
// be the separate passes it replaced, to the bit: the last step's second
// half-kick (with `tail`), the first half-kick (kick_columns), the drift
// (x += dt·v, one fused multiply-add as core/rounding.h rounds it), then the
// skin guard's count and the rebuild check's maximum, for lengths inside and
// past the vector width and with and without the tail.
#include <gtest/gtest.h>

#include <vector>

#include "core/grains/integrate.h"
#include "core/rng.h"
#include "core/rounding.h"

namespace gouge {
namespace {

struct Columns {
    std::vector<double> x, z, theta, vx, vz, omega, fx, fz, torque, inv_mass, inv_inertia, x_ref, z_ref;
};

Columns random_columns(int n, Rng& rng) {
    auto column = [&](double lo, double hi) {
        std::vector<double> c(n);
        for (double& v : c) v = lo + (hi - lo) * rng.uniform();
        return c;
    };
    Columns c;
    c.x = column(0.0, 40.0);
    c.z = column(0.0, 20.0);
    c.theta = column(-3.0, 3.0);
    c.vx = column(-0.05, 0.05);
    c.vz = column(-0.05, 0.05);
    c.omega = column(-0.1, 0.1);
    c.fx = column(-1e-3, 1e-3);
    c.fz = column(-1e-3, 1e-3);
    c.torque = column(-1e-4, 1e-4);
    c.inv_mass = column(0.5, 2.0);
    c.inv_inertia = column(5.0, 20.0);
    c.x_ref = c.x;
    c.z_ref = c.z;
    for (int i = 0; i < n; ++i) {
        c.x_ref[i] += 0.2 * (rng.uniform() - 0.5);
        c.z_ref[i] += 0.2 * (rng.uniform() - 0.5);
    }
    return c;
}

TEST(StepStart, OnePassIsTheSeparatePassesBitForBit) {
    const double h = 0.0287, dt = 0.0574, l = 40.0, speed = 0.06;
    Rng rng(11);
    for (const int n : {1, 7, 8, 13, 64, 1003}) {
        for (const bool tail : {false, true}) {
            const Columns start = random_columns(n, rng);
            Columns a = start, b = start;
            if (tail)
                kick_columns(n, h, a.vx.data(), a.vz.data(), a.omega.data(), a.fx.data(), a.fz.data(),
                             a.torque.data(), a.inv_mass.data(), a.inv_inertia.data());
            kick_columns(n, h, a.vx.data(), a.vz.data(), a.omega.data(), a.fx.data(), a.fz.data(), a.torque.data(),
                         a.inv_mass.data(), a.inv_inertia.data());
            for (int i = 0; i < n; ++i) {
                a.x[i] = plus_product(a.x[i], dt, a.vx[i]);
                a.z[i] = plus_product(a.z[i], dt, a.vz[i]);
                a.theta[i] = plus_product(a.theta[i], dt, a.omega[i]);
            }
            const int count = count_not_slower_than(n, speed, a.vx.data(), a.vz.data());
            const double largest = max_displacement_squared(n, l, a.x.data(), a.z.data(), a.x_ref.data(),
                                                            a.z_ref.data());
            const StepStart got = start_step_columns(
                n, tail, h, dt, speed, l, b.x.data(), b.z.data(), b.theta.data(), b.vx.data(), b.vz.data(),
                b.omega.data(), b.fx.data(), b.fz.data(), b.torque.data(), b.inv_mass.data(), b.inv_inertia.data(),
                b.x_ref.data(), b.z_ref.data());
            EXPECT_EQ(b.vx, a.vx) << n << (tail ? " with the tail" : "");
            EXPECT_EQ(b.vz, a.vz) << n;
            EXPECT_EQ(b.omega, a.omega) << n;
            EXPECT_EQ(b.x, a.x) << n;
            EXPECT_EQ(b.z, a.z) << n;
            EXPECT_EQ(b.theta, a.theta) << n;
            EXPECT_EQ(got.not_slower, count) << n;
            EXPECT_EQ(got.largest_displacement_squared, largest) << n;
            if (n == 1003) {
                EXPECT_GT(count, 0) << "some grains must be at or above the speed for the count to be tested";
            }
        }
    }
}

}  // namespace
}  // namespace gouge
