#include "core/grains/integrate.h"

#include <algorithm>
#include <cmath>

#include "core/rounding.h"

namespace gouge {

void kick_columns(int n, double h, double* __restrict vx, double* __restrict vz, double* __restrict omega,
                  const double* __restrict fx, const double* __restrict fz, const double* __restrict torque,
                  const double* __restrict inv_mass, const double* __restrict inv_inertia) {
    for (int i = 0; i < n; ++i) {
        vx[i] = plus_product(vx[i], h * fx[i], inv_mass[i]);
        vz[i] = plus_product(vz[i], h * fz[i], inv_mass[i]);
        omega[i] = plus_product(omega[i], h * torque[i], inv_inertia[i]);
    }
}

int count_not_slower_than(int n, double speed, const double* __restrict vx, const double* __restrict vz) {
    const double limit = speed * speed;
    int count = 0;
    for (int i = 0; i < n; ++i) count += !(vx[i] * vx[i] + vz[i] * vz[i] < limit);
    return count;
}

// Eight running maxima, one per lane, so that the loop has no chain of
// dependent comparisons and vectorises (a max is exact: any order gives the
// same answer, and like std::max a NaN never replaces a number).
double max_displacement_squared(int n, double box_length, const double* __restrict x,
                                const double* __restrict z, const double* __restrict x_ref,
                                const double* __restrict z_ref) {
    constexpr int kLanes = 8;
    const double inv_l = 1.0 / box_length;
    auto squared = [&](int i) {
        double dx = x[i] - x_ref[i];
        dx -= box_length * std::nearbyint(dx * inv_l);
        const double dz = z[i] - z_ref[i];
        return dx * dx + dz * dz;
    };
    double lane[kLanes] = {};
    int i = 0;
    for (; i + kLanes <= n; i += kLanes)
        for (int l = 0; l < kLanes; ++l) lane[l] = std::max(lane[l], squared(i + l));
    for (; i < n; ++i) lane[0] = std::max(lane[0], squared(i));
    return *std::max_element(lane, lane + kLanes);
}

StepStart start_step_columns(int n, bool tail, double h, double dt, double speed, double box_length,
                             double* __restrict x, double* __restrict z, double* __restrict theta,
                             double* __restrict vx, double* __restrict vz, double* __restrict omega,
                             const double* __restrict fx, const double* __restrict fz,
                             const double* __restrict torque, const double* __restrict inv_mass,
                             const double* __restrict inv_inertia, const double* __restrict x_ref,
                             const double* __restrict z_ref) {
    // The products are rounded as GCC contracts kick_columns' and the drift's
    // own loops (core/rounding.h): written out, since with two kicks in one
    // loop it would be free to take h·F/m once and round it apart.
    auto kick = [&](int i) {
        vx[i] = plus_product(vx[i], h * fx[i], inv_mass[i]);
        vz[i] = plus_product(vz[i], h * fz[i], inv_mass[i]);
        omega[i] = plus_product(omega[i], h * torque[i], inv_inertia[i]);
    };
    auto drift = [&](int i) {
        x[i] = plus_product(x[i], dt, vx[i]);
        z[i] = plus_product(z[i], dt, vz[i]);
        theta[i] = plus_product(theta[i], dt, omega[i]);
    };
    // One loop for each case, without a branch inside, so that both vectorise.
    if (tail)
        for (int i = 0; i < n; ++i) {
            kick(i);
            kick(i);
            drift(i);
        }
    else
        for (int i = 0; i < n; ++i) {
            kick(i);
            drift(i);
        }
    // The count and the maximum in passes of their own: a maximum vectorises
    // only in max_displacement_squared's lanes, and the range's columns are
    // still in the cache.
    StepStart out;
    out.not_slower = count_not_slower_than(n, speed, vx, vz);
    out.largest_displacement_squared = max_displacement_squared(n, box_length, x, z, x_ref, z_ref);
    return out;
}

}  // namespace gouge
