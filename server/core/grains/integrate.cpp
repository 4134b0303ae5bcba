#include "core/grains/integrate.h"

#include <algorithm>
#include <cmath>

namespace gouge {

void kick_columns(int n, double h, double* __restrict vx, double* __restrict vz, double* __restrict omega,
                  const double* __restrict fx, const double* __restrict fz, const double* __restrict torque,
                  const double* __restrict inv_mass, const double* __restrict inv_inertia) {
    for (int i = 0; i < n; ++i) {
        vx[i] += h * fx[i] * inv_mass[i];
        vz[i] += h * fz[i] * inv_mass[i];
        omega[i] += h * torque[i] * inv_inertia[i];
    }
}

void drift_columns(int n, double dt, double* __restrict x, double* __restrict z, double* __restrict theta,
                   const double* __restrict vx, const double* __restrict vz, const double* __restrict omega) {
    for (int i = 0; i < n; ++i) {
        x[i] += dt * vx[i];
        z[i] += dt * vz[i];
        theta[i] += dt * omega[i];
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

}  // namespace gouge
