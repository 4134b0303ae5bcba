#include "core/integrate.h"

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

int kick_drift_columns(int n, double h, double dt, double box_length, double limit_squared,
                       double* __restrict vx, double* __restrict vz, double* __restrict omega,
                       const double* __restrict fx, const double* __restrict fz, const double* __restrict torque,
                       const double* __restrict inv_mass, const double* __restrict inv_inertia,
                       double* __restrict x, double* __restrict z, double* __restrict theta,
                       const double* __restrict x_ref, const double* __restrict z_ref) {
    const double inv_l = 1.0 / box_length;
    int moved = 0;  // a count, not a max: GCC vectorises integer sums, not FP max reductions
    for (int i = 0; i < n; ++i) {
        const double vxi = vx[i] + h * fx[i] * inv_mass[i];
        const double vzi = vz[i] + h * fz[i] * inv_mass[i];
        const double wi = omega[i] + h * torque[i] * inv_inertia[i];
        vx[i] = vxi;
        vz[i] = vzi;
        omega[i] = wi;
        const double xi = x[i] + dt * vxi, zi = z[i] + dt * vzi;
        x[i] = xi;
        z[i] = zi;
        theta[i] += dt * wi;
        double dx = xi - x_ref[i];
        dx -= box_length * std::nearbyint(dx * inv_l);
        const double dz = zi - z_ref[i];
        moved += dx * dx + dz * dz > limit_squared;
    }
    return moved;
}

double max_displacement_squared(int n, double box_length, const double* __restrict x,
                                const double* __restrict z, const double* __restrict x_ref,
                                const double* __restrict z_ref) {
    const double inv_l = 1.0 / box_length;
    double largest = 0.0;
    for (int i = 0; i < n; ++i) {
        double dx = x[i] - x_ref[i];
        dx -= box_length * std::nearbyint(dx * inv_l);
        const double dz = z[i] - z_ref[i];
        largest = std::max(largest, dx * dx + dz * dz);
    }
    return largest;
}

}  // namespace gouge
