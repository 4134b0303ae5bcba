#pragma once
// Velocity-Verlet updates of the interior grains, as free functions on raw
// columns: GCC vectorises these loops, but not the same loops written as World
// members (it cannot prove the columns do not alias the object).
namespace gouge {

// v += h·F/m and omega += h·torque/I.
void kick_columns(int n, double h, double* __restrict vx, double* __restrict vz, double* __restrict omega,
                  const double* __restrict fx, const double* __restrict fz, const double* __restrict torque,
                  const double* __restrict inv_mass, const double* __restrict inv_inertia);

// The first half of a step in one pass: v += h·F/m, omega += h·torque/I,
// then x += dt·v, theta += dt·omega (the same operations as a kick followed by
// a drift). Returns how many grains are now farther than sqrt(limit_squared)
// from their position at the last neighbour build (x periodic): one pass over
// the columns instead of three.
int kick_drift_columns(int n, double h, double dt, double box_length, double limit_squared,
                       double* __restrict vx, double* __restrict vz, double* __restrict omega,
                       const double* __restrict fx, const double* __restrict fz, const double* __restrict torque,
                       const double* __restrict inv_mass, const double* __restrict inv_inertia,
                       double* __restrict x, double* __restrict z, double* __restrict theta,
                       const double* __restrict x_ref, const double* __restrict z_ref);

// Largest squared displacement since the last neighbour build (x periodic).
double max_displacement_squared(int n, double box_length, const double* __restrict x,
                                const double* __restrict z, const double* __restrict x_ref,
                                const double* __restrict z_ref);

}  // namespace gouge
