// The rebuild check's largest squared displacement (integrate.cpp), which
// keeps eight running maxima so that it vectorises: it must be the plain
// loop's maximum exactly, wherever the largest lies (in the lanes or in the
// remainder past the last multiple of eight), across the periodic seam, and
// like std::max it must pass over a NaN.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/grains/integrate.h"
#include "core/rng.h"

namespace gouge {
namespace {

double plain_maximum(int n, double l, const std::vector<double>& x, const std::vector<double>& z,
                     const std::vector<double>& x_ref, const std::vector<double>& z_ref) {
    double largest = 0.0;
    for (int i = 0; i < n; ++i) {
        double dx = x[i] - x_ref[i];
        dx -= l * std::nearbyint(dx * (1.0 / l));
        const double dz = z[i] - z_ref[i];
        largest = std::max(largest, dx * dx + dz * dz);
    }
    return largest;
}

TEST(RebuildCheck, LargestDisplacementIsThePlainLoopsWhereverItLies) {
    const double l = 40.0;
    Rng rng(11);
    int cases = 0;
    for (int n : {0, 1, 7, 8, 9, 15, 16, 17, 63, 64, 65, 1001}) {
        std::vector<double> x(n), z(n), x_ref(n), z_ref(n);
        for (int i = 0; i < n; ++i) {
            x_ref[i] = l * rng.uniform();
            z_ref[i] = 10.0 * rng.uniform();
            x[i] = x_ref[i] + 0.01 * (rng.uniform() - 0.5);
            z[i] = z_ref[i] + 0.01 * (rng.uniform() - 0.5);
        }
        for (int big = 0; big < n; ++big) {
            std::vector<double> xb = x;
            // Across the seam: moved by 0.05 past x = l, wrapped to near 0.
            xb[big] = std::fmod(x_ref[big] + l - 0.05 + 0.1 * (big % 3), l);
            const double got = max_displacement_squared(n, l, xb.data(), z.data(), x_ref.data(), z_ref.data());
            ASSERT_EQ(got, plain_maximum(n, l, xb, z, x_ref, z_ref)) << "n " << n << ", largest at " << big;
            ASSERT_GT(got, 0.0024) << "the moved grain must be the largest";
            ++cases;
        }
        if (n > 0) {
            std::vector<double> xn = x;
            xn[n / 2] = std::numeric_limits<double>::quiet_NaN();
            const double got = max_displacement_squared(n, l, xn.data(), z.data(), x_ref.data(), z_ref.data());
            EXPECT_EQ(got, plain_maximum(n, l, xn, z, x_ref, z_ref)) << "NaN at " << n / 2 << " of " << n;
            EXPECT_FALSE(std::isnan(got));
        }
    }
    std::printf("[ measured ] %d placements of the largest displacement, all equal to the plain loop's\n", cases);
}

}  // namespace
}  // namespace gouge
