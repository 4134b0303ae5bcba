#pragma once
// Velocity-Verlet updates of the interior grains, as free functions on raw
// columns: GCC vectorises these loops, but not the same loops written as World
// members (it cannot prove the columns do not alias the object).
namespace gouge {

// v += h·F/m and omega += h·torque/I.
void kick_columns(int n, double h, double* __restrict vx, double* __restrict vz, double* __restrict omega,
                  const double* __restrict fx, const double* __restrict fz, const double* __restrict torque,
                  const double* __restrict inv_mass, const double* __restrict inv_inertia);

// How many of n velocities are not below `speed` (NaN counts): a count, not a
// max, so that a non-finite velocity cannot hide in the comparison.
int count_not_slower_than(int n, double speed, const double* __restrict vx, const double* __restrict vz);

// The start of a step for n grains: with `tail`, the last step's second
// half-kick; then the first half-kick v += h·F/m (and omega) and the drift
// x += dt·v (and theta), in one pass over the columns instead of two or
// three, with each grain's arithmetic that of kick_columns and the drift run
// one after another (so the bits are theirs); then count_not_slower_than
// (`speed`) and max_displacement_squared, which it returns.
struct StepStart {
    int not_slower = 0;
    double largest_displacement_squared = 0.0;
};
StepStart start_step_columns(int n, bool tail, double h, double dt, double speed, double box_length,
                             double* __restrict x, double* __restrict z, double* __restrict theta,
                             double* __restrict vx, double* __restrict vz, double* __restrict omega,
                             const double* __restrict fx, const double* __restrict fz,
                             const double* __restrict torque, const double* __restrict inv_mass,
                             const double* __restrict inv_inertia, const double* __restrict x_ref,
                             const double* __restrict z_ref);

// Largest squared displacement since the last neighbour build (x periodic).
double max_displacement_squared(int n, double box_length, const double* __restrict x,
                                const double* __restrict z, const double* __restrict x_ref,
                                const double* __restrict z_ref);

}  // namespace gouge
