#include "core/fluid/compact_coupling.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/fluid/permeability.h"

namespace gouge {

namespace {
// A grain's two z faces and the weight of the upper one. Face f sits at row
// coordinate f − ½ for 1 ≤ f ≤ nz − 1; the wall faces 0 and nz sit on the
// boundary rows (0 and nz − 1), so the first and last intervals are half long.
struct Span {
    int lower;
    double upper_weight;
};

Span wall_row_z_faces(double sz, int nz) {
    if (sz < 0.5) return {0, sz / 0.5};
    if (sz >= nz - 1.5) return {nz - 1, (sz - (nz - 1.5)) / 0.5};
    const int f = static_cast<int>(sz + 0.5);
    return {f, sz + 0.5 - f};
}

// On a cell grid face f (1 ≤ f ≤ nz) lies f − 1 cell heights above the bottom
// face: face 1 is the bottom wall's, face nz the top wall's, the others lie
// between cells f − 1 and f. `across` is in cell heights, so the faces are
// evenly spaced.
Span cell_z_faces(double across, int nz) {
    const int f = std::min(1 + static_cast<int>(across), nz - 1);
    return {f, across - (f - 1)};
}

Span z_faces(const FluidGrid& grid, double across) {
    return grid.cells() ? cell_z_faces(across, grid.nz) : wall_row_z_faces(across, grid.nz);
}

// The bottom wall's z face: grains feel nothing from it (the fixed wall takes
// its force) and its solid velocity is the wall's.
int bottom_wall_face(const FluidGrid& grid) { return grid.cells() ? 1 : 0; }

// A grain's two x faces (face i is right of column i, at i + ½; periodic)
// and the weight of the right one.
Span x_faces(double sx, int nx) {
    const double t = sx - 0.5;  // ≥ −0.5, so floor(t) is −1 or the truncation
    int f = t < 0.0 ? -1 : static_cast<int>(t);
    const double w = t - f;
    if (f < 0) f += nx;
    return {f, w};
}

// The grain's cell: column i, row j, from its stencil.
struct Place {
    int i, j, right;
    double fx, fz;
};

Place place_of(const GrainStencils& s, int p, int nx) {
    const int i = s.column[p];
    return {i, s.row[p], i + 1 == nx ? 0 : i + 1, s.fx[p], s.fz[p]};
}

// The smallest solid volume a face is given, as the porosity clamp does for
// nodes: a face with (almost) no grains neither divides by zero nor pushes a
// grain that barely reaches it with the whole face's force.
double min_solid(double area) { return (1.0 - kPhiMax) * area; }
}  // namespace

void compact_deposit(const FluidGrid& grid, const Grains& grains, const TopWall& wall, const GrainStencils& s,
                     FaceDeposit& faces, std::vector<double>& q) {
    const int nx = grid.nx, nz = grid.nz;
    std::vector<double>& zs = faces.z_solid;
    std::vector<double>& xs = faces.x_solid;
    zs.assign(static_cast<std::size_t>(nx) * (nz + 1), 0.0);
    xs.assign(grid.size(), 0.0);
    std::vector<double> uz(zs.size(), 0.0), ux(xs.size(), 0.0);
    // Σ_i w_if V_i and Σ_i w_if V_i u_i per face; serial, in grain order, so
    // the sums do not depend on the thread count.
    for (int p = 0; p < grains.n_interior; ++p) {
        const Place c = place_of(s, p, nx);
        const double v = s.volume[p];
        const Span z = z_faces(grid, s.across[p]);
        const int f0 = z.lower * nx, f1 = (z.lower + 1) * nx;
        const double w00 = (1 - c.fx) * (1 - z.upper_weight) * v, w10 = c.fx * (1 - z.upper_weight) * v;
        const double w01 = (1 - c.fx) * z.upper_weight * v, w11 = c.fx * z.upper_weight * v;
        const double vz = grains.vz[p];
        zs[f0 + c.i] += w00, zs[f0 + c.right] += w10, zs[f1 + c.i] += w01, zs[f1 + c.right] += w11;
        uz[f0 + c.i] += w00 * vz, uz[f0 + c.right] += w10 * vz, uz[f1 + c.i] += w01 * vz,
            uz[f1 + c.right] += w11 * vz;
        if (nx > 1) {
            const Span x = x_faces(c.i + c.fx, nx);
            const int x1 = x.lower + 1 == nx ? 0 : x.lower + 1;
            const int r0 = c.j * nx, r1 = (c.j + 1) * nx;
            const double a00 = (1 - x.upper_weight) * (1 - c.fz) * v, a10 = x.upper_weight * (1 - c.fz) * v;
            const double a01 = (1 - x.upper_weight) * c.fz * v, a11 = x.upper_weight * c.fz * v;
            const double vx = grains.vx[p];
            xs[r0 + x.lower] += a00, xs[r0 + x1] += a10, xs[r1 + x.lower] += a01, xs[r1 + x1] += a11;
            ux[r0 + x.lower] += a00 * vx, ux[r0 + x1] += a10 * vx, ux[r1 + x.lower] += a01 * vx,
                ux[r1 + x1] += a11 * vx;
        }
    }
    // U_f = Σ w V u / S_f: a rigid motion is the same velocity on every face,
    // so it compresses nothing. The wall faces move with the walls. The raw
    // sums, before the bound, are what a grain's drag is relative to.
    const double dx = grid.dx(), v_top = wall.held ? 0.0 : wall.vz;
    const int bottom = bottom_wall_face(grid);
    faces.z_momentum = uz;
    faces.z_volume = zs;
    faces.x_momentum = ux;
    faces.x_volume = xs;
    faces.top_velocity = v_top;
    for (int f = 0; f <= nz; ++f)
        for (int i = 0; i < nx; ++i) {
            const int k = f * nx + i;
            zs[k] = std::max(zs[k], min_solid(dx * grid.dz()));
            uz[k] = f <= bottom ? 0.0 : f == nz ? v_top : uz[k] / zs[k];
        }
    // A cell grid's row 0 is the reservoir's, with no area and no grains.
    const int first_row = grid.cells() ? 1 : 0;
    for (int j = 0; j < nz; ++j)
        for (int i = 0; i < nx; ++i) {
            const int k = grid.index(i, j);
            xs[k] = std::max(xs[k], min_solid(dx * (j < first_row ? grid.dz() : grid.row_height(j))));
            ux[k] = nx > 1 && j >= first_row ? ux[k] / xs[k] : 0.0;
        }
    q.assign(grid.size(), 0.0);
    for (int j = first_row; j < nz; ++j)
        for (int i = 0; i < nx; ++i) {
            const int left = i == 0 ? nx - 1 : i - 1;
            double qk = dx * (uz[(j + 1) * nx + i] - uz[j * nx + i]);
            if (nx > 1) qk += grid.row_height(j) * (ux[grid.index(i, j)] - ux[grid.index(left, j)]);
            q[grid.index(i, j)] = qk;
        }
}

void compact_gradients(const FluidGrid& grid, const std::vector<double>& p, const FaceDeposit& faces,
                       FaceGradients& out) {
    const int nx = grid.nx, nz = grid.nz;
    out.gz.assign(static_cast<std::size_t>(nx) * (nz + 1), 0.0);  // wall faces: nothing on the grains
    out.gx.assign(grid.size(), 0.0);
    const double dx = grid.dx();
    for (int f = bottom_wall_face(grid) + 1; f < nz; ++f)
        for (int i = 0; i < nx; ++i)
            out.gz[f * nx + i] = dx * (p[grid.index(i, f - 1)] - p[grid.index(i, f)]) / faces.z_solid[f * nx + i];
    if (nx > 1)
        for (int j = 0; j < nz; ++j)
            for (int i = 0; i < nx; ++i) {
                const int right = i + 1 == nx ? 0 : i + 1;
                out.gx[grid.index(i, j)] = grid.row_height(j) * (p[grid.index(i, j)] - p[grid.index(right, j)]) /
                                           faces.x_solid[grid.index(i, j)];
            }
}

namespace {
// A face field (z faces, x faces) at grain p's centre, with the weights its
// deposit gave those faces: what the force reads from the face gradients and
// the drag from the face velocities.
struct AtGrain {
    double x, z;
};

AtGrain at_grain(const FluidGrid& grid, const GrainStencils& s, int p, const std::vector<double>& on_z,
                 const std::vector<double>& on_x) {
    const int nx = grid.nx;
    const Place c = place_of(s, p, nx);
    const Span z = z_faces(grid, s.across[p]);
    const double at_z = (1 - z.upper_weight) * ((1 - c.fx) * on_z[z.lower * nx + c.i] + c.fx * on_z[z.lower * nx + c.right]) +
                        z.upper_weight * ((1 - c.fx) * on_z[(z.lower + 1) * nx + c.i] +
                                          c.fx * on_z[(z.lower + 1) * nx + c.right]);
    double at_x = 0.0;
    if (nx > 1) {
        const Span x = x_faces(c.i + c.fx, nx);
        const int x1 = x.lower + 1 == nx ? 0 : x.lower + 1;
        at_x = (1 - c.fz) * ((1 - x.upper_weight) * on_x[grid.index(x.lower, c.j)] +
                             x.upper_weight * on_x[grid.index(x1, c.j)]) +
               c.fz * ((1 - x.upper_weight) * on_x[grid.index(x.lower, c.j + 1)] +
                       x.upper_weight * on_x[grid.index(x1, c.j + 1)]);
    }
    return {at_x, at_z};
}
}  // namespace

template <bool Hold>
void compact_grain_forces(const FluidGrid& grid, const FaceGradients& g, const GrainStencils& s, int begin, int end,
                          double* fx, double* fz) {
    for (int p = begin; p < end; ++p) {
        const AtGrain e = at_grain(grid, s, p, g.gz, g.gx);
        const double v = s.volume[p];
        if (Hold) {
            fx[p] = v * e.x;
            fz[p] = v * e.z;
        } else {
            fx[p] += v * e.x;
            fz[p] += v * e.z;
        }
    }
}

template void compact_grain_forces<true>(const FluidGrid&, const FaceGradients&, const GrainStencils&, int, int,
                                         double*, double*);
template void compact_grain_forces<false>(const FluidGrid&, const FaceGradients&, const GrainStencils&, int, int,
                                          double*, double*);

namespace {
// One of a grain's four faces in one direction: its index, the grain's
// weight on it (without the volume), and whether it is a wall's.
struct FaceShare {
    int k;
    double w;
    bool wall;
};

// Grain p's z faces (z = true) or x faces, as the deposit weighs them.
std::array<FaceShare, 4> face_shares(const FluidGrid& grid, const GrainStencils& s, int p, bool z) {
    const int nx = grid.nx;
    const Place c = place_of(s, p, nx);
    if (z) {
        const Span span = z_faces(grid, s.across[p]);
        const int bottom = bottom_wall_face(grid), lower = span.lower, upper = span.lower + 1;
        const bool wall_lower = lower <= bottom || lower == grid.nz, wall_upper = upper <= bottom || upper == grid.nz;
        const double wl = 1 - span.upper_weight, wu = span.upper_weight;
        return {{{lower * nx + c.i, wl * (1 - c.fx), wall_lower},
                 {lower * nx + c.right, wl * c.fx, wall_lower},
                 {upper * nx + c.i, wu * (1 - c.fx), wall_upper},
                 {upper * nx + c.right, wu * c.fx, wall_upper}}};
    }
    const Span span = x_faces(c.i + c.fx, nx);
    const int x1 = span.lower + 1 == nx ? 0 : span.lower + 1;
    const double wl = 1 - c.fz, wu = c.fz;
    return {{{grid.index(span.lower, c.j), wl * (1 - span.upper_weight), false},
             {grid.index(x1, c.j), wl * span.upper_weight, false},
             {grid.index(span.lower, c.j + 1), wu * (1 - span.upper_weight), false},
             {grid.index(x1, c.j + 1), wu * span.upper_weight, false}}};
}

// The solid around grain p in one direction: Σ_f w (M_f − w V u) over Σ_f w
// (S_f − w V), a wall face counting as solid at its wall's velocity (the
// top one's is `top`: a wall face at the bottom is at rest), with the
// denominator (what the reaction of p's drag is shared by) and the top
// wall's part of it.
struct Around {
    double velocity, volume, top_wall_volume;
};

Around around(const FluidGrid& grid, const GrainStencils& s, int p, const std::array<FaceShare, 4>& shares,
              const std::vector<double>& m, const std::vector<double>& sv, double u, double top) {
    const double v = s.volume[p];
    double momentum = 0.0, volume = 0.0, top_wall = 0.0;
    for (const FaceShare& f : shares) {
        if (f.wall) {
            const bool at_top = f.k >= grid.nz * grid.nx;
            momentum += f.w * (at_top ? top : 0.0) * sv[f.k];
            volume += f.w * sv[f.k];
            if (at_top) top_wall += f.w * sv[f.k];
        } else {
            momentum += f.w * (m[f.k] - f.w * v * u);
            volume += f.w * (sv[f.k] - f.w * v);
        }
    }
    return {volume > 0 ? momentum / volume : 0.0, volume, top_wall};
}

// γ_p·V_p, the drag coefficient of grain p [E·t0·d̄]: the nodes' per grain
// volume, bilinear at its centre, times its volume.
double drag_coefficient(const FluidGrid& grid, const GrainStencils& s, const std::vector<double>& drag, int p) {
    const int nx = grid.nx, k00 = s.k00[p], k10 = s.k10[p];
    const double cx = s.fx[p], cz = s.fz[p];
    const double per_volume = (1 - cz) * ((1 - cx) * drag[k00] + cx * drag[k10]) +
                              cz * ((1 - cx) * drag[k00 + nx] + cx * drag[k10 + nx]);
    return per_volume * s.volume[p];
}

// The rate that relaxes grain p's velocity relative to the solid around it
// exactly over one step, as for two bodies, the grain (m_p) and that solid
// (its mass ρ·D, D the volume its reaction is shared by): with their reduced
// mass μ = m_p·D/(V_p + D), μ/dt·(1 − exp(−γV·dt/μ)). That is γV where
// γV·dt ≪ μ, and at a low permeability, where γ is huge, at most μ/dt, so
// that grain and solid meet in one step and neither overshoots.
double drag_rate(double coefficient, double mass, double volume, double around, double dt) {
    const double mu = around > 0 ? mass * around / (volume + around) : mass;
    return mu / dt * -std::expm1(-coefficient * dt / mu);
}

// One axis of the drag: z (its faces include the walls') or x, the faces'
// sums along it and the grains' velocities along it.
struct DragAxis {
    bool z;
    const std::vector<double>& momentum;
    const std::vector<double>& volume;
    const std::vector<double>& velocity;
    double top;  // the top wall's velocity along the axis

    static DragAxis of_z(const FaceDeposit& f, const Grains& g) {
        return {true, f.z_momentum, f.z_volume, g.vz, f.top_velocity};
    }
    static DragAxis of_x(const FaceDeposit& f, const Grains& g) { return {false, f.x_momentum, f.x_volume, g.vx, 0.0}; }
};

// Grain p along one axis: its faces, the solid around it and the drag's rate.
struct AxisDrag {
    std::array<FaceShare, 4> shares;
    Around solid;
    double rate;
};

AxisDrag axis_drag(const FluidGrid& grid, const GrainStencils& s, const Grains& grains, const DragAxis& a,
                   double coefficient, double dt, int p) {
    AxisDrag d;
    d.shares = face_shares(grid, s, p, a.z);
    d.solid = around(grid, s, p, d.shares, a.momentum, a.volume, a.velocity[p], a.top);
    d.rate = drag_rate(coefficient, grains.mass[p], s.volume[p], d.solid.volume, dt);
    return d;
}

// The drag with its reaction along one axis, added to force (indexed by
// grain); returns the top wall's share. Two passes: each grain's drag and
// what it owes each of its faces, Σ_p w_pf·R_p/D_p, then each grain's share
// of what its faces are owed, V_j Σ_f w_jf (owed_f − its own w_jf·R_j/D_j).
double drag_along(const FluidGrid& grid, const GrainStencils& s, const Grains& grains, const DragAxis& a,
                  const std::vector<double>& coefficients, double dt, std::vector<double>& force) {
    const int n = grains.n_interior;
    static thread_local std::vector<double> owed, per_share;
    static thread_local std::vector<std::array<FaceShare, 4>> shares;
    owed.assign(a.volume.size(), 0.0);
    per_share.assign(n, 0.0);
    shares.resize(n);
    double top_wall = 0.0;
    for (int p = 0; p < n; ++p) {
        const AxisDrag d = axis_drag(grid, s, grains, a, coefficients[p], dt, p);
        shares[p] = d.shares;
        const double r = d.rate * (a.velocity[p] - d.solid.velocity);
        force[p] -= r;
        if (d.solid.volume > 0) {
            per_share[p] = r / d.solid.volume;
            top_wall += d.solid.top_wall_volume * per_share[p];
            for (const FaceShare& face : shares[p])
                if (!face.wall) owed[face.k] += face.w * per_share[p];
        }
    }
    for (int p = 0; p < n; ++p) {
        const double v = s.volume[p];
        for (const FaceShare& face : shares[p])
            if (!face.wall) force[p] += v * face.w * (owed[face.k] - face.w * per_share[p]);
    }
    return top_wall;
}
}  // namespace

double compact_drag_with_reaction(const FluidGrid& grid, const FaceDeposit& f, const GrainStencils& s,
                                  const std::vector<double>& drag, const Grains& grains, double dt,
                                  std::vector<double>& fx, std::vector<double>& fz) {
    const int n = grains.n_interior;
    static thread_local std::vector<double> coefficients;
    coefficients.resize(n);
    for (int p = 0; p < n; ++p) coefficients[p] = drag_coefficient(grid, s, drag, p);
    fx.assign(n, 0.0);
    fz.assign(n, 0.0);
    const double top_wall = drag_along(grid, s, grains, DragAxis::of_z(f, grains), coefficients, dt, fz);
    if (grid.nx > 1) drag_along(grid, s, grains, DragAxis::of_x(f, grains), coefficients, dt, fx);
    return top_wall;
}

void compact_drag_terms(const FluidGrid& grid, const FaceDeposit& f, const GrainStencils& s,
                        const std::vector<double>& drag, const Grains& grains, double dt, int begin, int end,
                        DragTerms& out) {
    for (int p = begin; p < end; ++p) {
        const double coefficient = drag_coefficient(grid, s, drag, p);
        const AxisDrag z = axis_drag(grid, s, grains, DragAxis::of_z(f, grains), coefficient, dt, p);
        out.rate_z[p] = z.rate;
        out.solid_vz[p] = z.solid.velocity;
        if (grid.nx > 1) {  // one column has no x faces: no drag along x
            const AxisDrag x = axis_drag(grid, s, grains, DragAxis::of_x(f, grains), coefficient, dt, p);
            out.rate_x[p] = x.rate;
            out.solid_vx[p] = x.solid.velocity;
        } else {
            out.rate_x[p] = out.solid_vx[p] = 0.0;
        }
    }
}

double compact_wall_force(const FluidGrid& grid, const std::vector<double>& p) {
    double top = 0.0;
    for (int i = 0; i < grid.nx; ++i) top += p[grid.index(i, grid.nz - 1)];
    return top * grid.dx();
}

}  // namespace gouge
