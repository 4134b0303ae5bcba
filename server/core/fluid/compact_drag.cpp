#include "core/fluid/compact_drag.h"

#include "core/fluid/compact_faces.h"

namespace gouge {

namespace {
using namespace compact_faces;

// γ_p·V_p, the drag coefficient of grain p [E·t0·d̄]: the nodes' per grain
// volume, bilinear at its centre, times its volume.
double drag_coefficient(const FluidGrid& grid, const GrainStencils& s, const std::vector<double>& drag, int p) {
    const int nx = grid.nx, k00 = s.k00[p], k10 = s.k10[p];
    const double cx = s.fx[p], cz = s.fz[p];
    const double per_volume = (1 - cz) * ((1 - cx) * drag[k00] + cx * drag[k10]) +
                              cz * ((1 - cx) * drag[k00 + nx] + cx * drag[k10 + nx]);
    return per_volume * s.volume[p];
}

// (1 − e^(−x))/x, what share of γV the exact relaxation over x = γV·dt/μ
// keeps, with e^x as its Taylor sum to x¹²/12!: (T − 1)/(x·T), in one
// division and no call, so that the loop vectorises. T is below e^x, so the
// share is below the exact one (never an overshoot) by at most 2.5e-5 of it
// (at x ≈ 7; 4e-11 at x = 1, rounding below 0.1); past x = 50 it is 1/x, as
// exact as e^(−50) allows.
inline double relaxed_share(double x) {
    constexpr double kFactorial[] = {1.0,       1.0,        2.0,         6.0,          24.0,          120.0, 720.0,
                                     5040.0,    40320.0,    362880.0,    3628800.0,    39916800.0,    479001600.0};
    double sum = 1.0 / kFactorial[12];  // (T − 1)/x, by Horner
    for (int k = 11; k >= 1; --k) sum = sum * x + 1.0 / kFactorial[k];
    const double t = sum * x + 1.0;
    // One division of selected operands: a division under a condition keeps
    // GCC from vectorising the loop (it might trap).
    return (x > 50.0 ? 1.0 : sum) / (x > 50.0 ? x : t);
}

// A solid around a grain smaller than this share of the grain is the rounding
// of the grain's own share of its faces, not other grains: none.
constexpr double kNoSolidAround = 1e-9;

// The drag's arithmetic on columns: each grain's rate, the solid's velocity
// around it, its drag (taken from f) and what it owes per unit of its faces'
// weight. A function of its own so that GCC sees the columns' restrict (it
// does not on local pointers) and vectorises it.
void relax(int n, const double* __restrict around, const double* __restrict momentum,
           const double* __restrict volume, const double* __restrict mass, const double* __restrict coefficient,
           const double* __restrict velocity, double dt, double* __restrict rate, double* __restrict solid_v,
           double* __restrict share, double* __restrict f) {
    for (int p = 0; p < n; ++p) {
        // μ = m·D/(V + D), or m with no solid around; x = γV·dt/μ.
        const bool any = around[p] > kNoSolidAround * volume[p];
        const double d = any ? around[p] : 1.0;
        const double mu_top = any ? mass[p] * d : mass[p], mu_bottom = any ? volume[p] + d : 1.0;
        const double x = coefficient[p] * dt * mu_bottom / mu_top;
        const double r_p = coefficient[p] * relaxed_share(x);
        const double per_volume = (any ? 1.0 : 0.0) / d;
        const double solid = momentum[p] * per_volume;
        const double r = r_p * (velocity[p] - solid);
        rate[p] = r_p;
        solid_v[p] = solid;
        share[p] = r * per_volume;
        f[p] -= r;
    }
}
}  // namespace

// The z faces: f·nx + i for f = 0 … nz (compact_coupling.h), rows f ≤ the
// bottom wall's face and f = nz the walls'.
void GrainDrag::place_z(const FluidGrid& grid, const GrainStencils& s, int n) {
    const int nx = grid.nx;
    for (int c = 0; c < 4; ++c) z_.face[c].resize(n), z_.weight[c].resize(n);
    for (int p = 0; p < n; ++p) {
        const Place c = place_of(s, p, nx);
        const Span span = z_faces(grid, s.across[p]);
        const int lower = span.lower * nx, upper = lower + nx;
        const double wu = span.upper_weight, wl = 1 - wu;
        z_.face[0][p] = lower + c.i, z_.weight[0][p] = wl * (1 - c.fx);
        z_.face[1][p] = lower + c.right, z_.weight[1][p] = wl * c.fx;
        z_.face[2][p] = upper + c.i, z_.weight[2][p] = wu * (1 - c.fx);
        z_.face[3][p] = upper + c.right, z_.weight[3][p] = wu * c.fx;
    }
}

// The x faces: j·nx + i, the face right of node (i, j); periodic.
void GrainDrag::place_x(const FluidGrid& grid, const GrainStencils& s, int n) {
    const int nx = grid.nx;
    for (int c = 0; c < 4; ++c) x_.face[c].resize(n), x_.weight[c].resize(n);
    for (int p = 0; p < n; ++p) {
        const Place c = place_of(s, p, nx);
        const Span span = x_faces(c.i + c.fx, nx);
        const int right = span.lower + 1 == nx ? 0 : span.lower + 1;
        const int row = c.j * nx, above = row + nx;
        const double wr = span.upper_weight, wl = 1 - wr;
        x_.face[0][p] = row + span.lower, x_.weight[0][p] = (1 - c.fz) * wl;
        x_.face[1][p] = row + right, x_.weight[1][p] = (1 - c.fz) * wr;
        x_.face[2][p] = above + span.lower, x_.weight[2][p] = c.fz * wl;
        x_.face[3][p] = above + right, x_.weight[3][p] = c.fz * wr;
    }
}

// Four passes, each a loop over the grains without branches: the solid
// around each grain; its rate, drag and what it owes per unit of its faces'
// weight, R_p/D_p; that owed scattered onto the faces, Σ_p w_pf·R_p/D_p; and
// each grain's share of what its own faces are owed, V_j Σ_f w_jf (owed_f −
// w_jf·R_j/D_j), its own part taken out.
void GrainDrag::drag_along(Axis& a, const FaceSums& sums, const GrainStencils& s, const Grains& grains,
                           const double* __restrict velocity, double dt, std::vector<double>& force) {
    const int n = grains.n_interior;
    a.own_square.resize(n), a.momentum.resize(n), a.around.resize(n);
    a.rate.resize(n), a.solid_v.resize(n), a.share.resize(n);
    const int* __restrict k0 = a.face[0].data();
    const int* __restrict k1 = a.face[1].data();
    const int* __restrict k2 = a.face[2].data();
    const int* __restrict k3 = a.face[3].data();
    const double* __restrict w0 = a.weight[0].data();
    const double* __restrict w1 = a.weight[1].data();
    const double* __restrict w2 = a.weight[2].data();
    const double* __restrict w3 = a.weight[3].data();
    const double* __restrict fm = sums.momentum;
    const double* __restrict fv = sums.volume;
    const double* __restrict own = sums.own;
    const double* __restrict volume = s.volume.data();
    const double* __restrict mass = grains.mass.data();
    const double* __restrict coefficient = coefficient_.data();
    double* __restrict own_square = a.own_square.data();
    double* __restrict rate = a.rate.data();
    double* __restrict solid_v = a.solid_v.data();
    double* __restrict share = a.share.data();
    double* __restrict f = force.data();
    // Gathers (scalar: gathers do not pay here), then the arithmetic on
    // columns alone, which vectorises.
    double* __restrict momentum = a.momentum.data();
    double* __restrict around = a.around.data();
    for (int p = 0; p < n; ++p) {
        const double m = w0[p] * fm[k0[p]] + w1[p] * fm[k1[p]] + w2[p] * fm[k2[p]] + w3[p] * fm[k3[p]];
        const double v = w0[p] * fv[k0[p]] + w1[p] * fv[k1[p]] + w2[p] * fv[k2[p]] + w3[p] * fv[k3[p]];
        const double w_sq = own[k0[p]] * w0[p] * w0[p] + own[k1[p]] * w1[p] * w1[p] + own[k2[p]] * w2[p] * w2[p] +
                            own[k3[p]] * w3[p] * w3[p];
        own_square[p] = w_sq;
        momentum[p] = m - volume[p] * velocity[p] * w_sq;
        around[p] = v - volume[p] * w_sq;
    }
    relax(n, around, momentum, volume, mass, coefficient, velocity, dt, rate, solid_v, share, f);
    a.owed.assign(sums.count, 0.0);
    double* __restrict owed = a.owed.data();
    for (int p = 0; p < n; ++p) {
        owed[k0[p]] += w0[p] * share[p];
        owed[k1[p]] += w1[p] * share[p];
        owed[k2[p]] += w2[p] * share[p];
        owed[k3[p]] += w3[p] * share[p];
    }
    for (int p = 0; p < n; ++p) {
        const double gained = own[k0[p]] * w0[p] * owed[k0[p]] + own[k1[p]] * w1[p] * owed[k1[p]] +
                              own[k2[p]] * w2[p] * owed[k2[p]] + own[k3[p]] * w3[p] * owed[k3[p]];
        f[p] += volume[p] * (gained - share[p] * own_square[p]);
    }
}

double GrainDrag::apply(const FluidGrid& grid, const FaceDeposit& faces, const GrainStencils& s,
                        const std::vector<double>& drag, const Grains& grains, double dt, std::vector<double>& fx,
                        std::vector<double>& fz) {
    const int n = grains.n_interior, nx = grid.nx, nz = grid.nz;
    coefficient_.resize(n);
    for (int p = 0; p < n; ++p) coefficient_[p] = drag_coefficient(grid, s, drag, p);
    fx.assign(n, 0.0);
    fz.assign(n, 0.0);

    // z: a wall face is solid at its wall's velocity (the top one's, or rest
    // at the bottom), and no grain's own share is taken out of it.
    place_z(grid, s, n);
    const int bottom = bottom_wall_face(grid), z_count = nx * (nz + 1);
    z_wall_momentum_.resize(z_count), z_own_.resize(z_count);
    for (int k = 0; k < z_count; ++k) {
        const int row = k / nx;
        const bool wall = row <= bottom || row == nz;
        const double wall_velocity = row == nz ? faces.top_velocity : 0.0;
        z_wall_momentum_[k] = wall ? wall_velocity * faces.z_volume[k] : faces.z_momentum[k];
        z_own_[k] = wall ? 0.0 : 1.0;
    }
    drag_along(z_, {z_wall_momentum_.data(), faces.z_volume.data(), z_own_.data(), z_count}, s, grains,
               grains.vz.data(), dt, fz);
    // The top wall's share: Σ over its faces of S_f·owed_f, what the grains
    // whose solid around included it owe it.
    double on_top_wall = 0.0;
    for (int i = 0; i < nx; ++i) on_top_wall += faces.z_volume[nz * nx + i] * z_.owed[nz * nx + i];

    // x: one column has no x faces, and no drag along x.
    has_x_ = nx > 1;
    if (has_x_) {
        place_x(grid, s, n);
        const int x_count = static_cast<int>(faces.x_volume.size());
        x_own_.assign(x_count, 1.0);
        drag_along(x_, {faces.x_momentum.data(), faces.x_volume.data(), x_own_.data(), x_count}, s, grains,
                   grains.vx.data(), dt, fx);
    }
    return on_top_wall;
}

DragTerms GrainDrag::terms() const {
    DragTerms t{x_.rate, z_.rate, x_.solid_v, z_.solid_v};
    if (!has_x_) t.rate_x.assign(z_.rate.size(), 0.0), t.solid_vx.assign(z_.rate.size(), 0.0);
    return t;
}

}  // namespace gouge
