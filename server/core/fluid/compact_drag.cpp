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

// Four passes, each a loop over the grains without branches: the solid
// around each grain; its rate, drag and what it owes per unit of its faces'
// weight, R_p/D_p; that owed scattered onto the faces, Σ_p w_pf·R_p/D_p; and
// each grain's share of what its own faces are owed, V_j Σ_f w_jf (owed_f −
// w_jf·R_j/D_j), its own part taken out.
void GrainDrag::drag_along(Axis& a, const FaceStencil& on, const GrainStencils& s, const Grains& grains,
                           const double* __restrict velocity, double dt, std::vector<double>& force) {
    const int n = grains.n_interior;
    a.own_square.resize(n), a.momentum.resize(n), a.around.resize(n);
    a.rate.resize(n), a.solid_v.resize(n), a.share.resize(n);
    const int* __restrict k0 = on.face[0].data();
    const int* __restrict k1 = on.face[1].data();
    const int* __restrict k2 = on.face[2].data();
    const int* __restrict k3 = on.face[3].data();
    const double* __restrict w0 = on.weight[0].data();
    const double* __restrict w1 = on.weight[1].data();
    const double* __restrict w2 = on.weight[2].data();
    const double* __restrict w3 = on.weight[3].data();
    Face* __restrict fc = a.faces.data();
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
        const Face &f0 = fc[k0[p]], &f1 = fc[k1[p]], &f2 = fc[k2[p]], &f3 = fc[k3[p]];
        const double m = w0[p] * f0.momentum + w1[p] * f1.momentum + w2[p] * f2.momentum + w3[p] * f3.momentum;
        const double v = w0[p] * f0.volume + w1[p] * f1.volume + w2[p] * f2.volume + w3[p] * f3.volume;
        const double w_sq =
            f0.own * w0[p] * w0[p] + f1.own * w1[p] * w1[p] + f2.own * w2[p] * w2[p] + f3.own * w3[p] * w3[p];
        own_square[p] = w_sq;
        momentum[p] = m - volume[p] * velocity[p] * w_sq;
        around[p] = v - volume[p] * w_sq;
    }
    relax(n, around, momentum, volume, mass, coefficient, velocity, dt, rate, solid_v, share, f);
    for (int p = 0; p < n; ++p) {
        fc[k0[p]].owed += w0[p] * share[p];
        fc[k1[p]].owed += w1[p] * share[p];
        fc[k2[p]].owed += w2[p] * share[p];
        fc[k3[p]].owed += w3[p] * share[p];
    }
    for (int p = 0; p < n; ++p) {
        const Face &f0 = fc[k0[p]], &f1 = fc[k1[p]], &f2 = fc[k2[p]], &f3 = fc[k3[p]];
        const double gained = f0.own * w0[p] * f0.owed + f1.own * w1[p] * f1.owed + f2.own * w2[p] * f2.owed +
                              f3.own * w3[p] * f3.owed;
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
    has_x_ = nx > 1;  // one column has no x faces, and no drag along x
    const int bottom = bottom_wall_face(grid), z_count = nx * (nz + 1);
    z_.faces.resize(z_count);
    for (int k = 0; k < z_count; ++k) {
        const int row = k / nx;
        const bool wall = row <= bottom || row == nz;
        const double wall_velocity = row == nz ? faces.top_velocity : 0.0;
        z_.faces[k] = {wall ? wall_velocity * faces.z_volume[k] : faces.z_momentum[k], faces.z_volume[k],
                       wall ? 0.0 : 1.0, 0.0};
    }
    drag_along(z_, s.z_faces, s, grains, grains.vz.data(), dt, fz);
    // The top wall's share: Σ over its faces of S_f·owed_f, what the grains
    // whose solid around included it owe it.
    double on_top_wall = 0.0;
    for (int i = 0; i < nx; ++i) on_top_wall += z_.faces[nz * nx + i].volume * z_.faces[nz * nx + i].owed;

    if (has_x_) {
        x_.faces.resize(faces.x_volume.size());
        for (std::size_t k = 0; k < x_.faces.size(); ++k)
            x_.faces[k] = {faces.x_momentum[k], faces.x_volume[k], 1.0, 0.0};
        drag_along(x_, s.x_faces, s, grains, grains.vx.data(), dt, fx);
    }
    return on_top_wall;
}

DragTerms GrainDrag::terms() const {
    DragTerms t{x_.rate, z_.rate, x_.solid_v, z_.solid_v};
    if (!has_x_) t.rate_x.assign(z_.rate.size(), 0.0), t.solid_vx.assign(z_.rate.size(), 0.0);
    return t;
}

}  // namespace gouge
