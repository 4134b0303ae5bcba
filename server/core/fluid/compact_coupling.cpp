#include "core/fluid/compact_coupling.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/fluid/compact_faces.h"
#include "core/fluid/permeability.h"

namespace gouge {

namespace {
using namespace compact_faces;

// The smallest solid volume a face is given, as the porosity clamp does for
// nodes: a face with (almost) no grains neither divides by zero nor pushes a
// grain that barely reaches it with the whole face's force.
double min_solid(double area) { return (1.0 - kPhiMax) * area; }
}  // namespace

void compact_face_sums(const FluidGrid& grid, const Grains& grains, const TopWall& wall, const GrainStencils& s,
                       FaceDeposit& faces) {
    const int nx = grid.nx, nz = grid.nz;
    std::vector<double>& zs = faces.z_volume;
    std::vector<double>& xs = faces.x_volume;
    std::vector<double>& uz = faces.z_momentum;
    std::vector<double>& ux = faces.x_momentum;
    zs.assign(static_cast<std::size_t>(nx) * (nz + 1), 0.0);
    xs.assign(grid.size(), 0.0);
    uz.assign(zs.size(), 0.0);
    ux.assign(xs.size(), 0.0);
    // Σ_i w_if V_i and Σ_i w_if V_i u_i per face at the grains' face
    // stencils; serial, in grain order, so the sums do not depend on the
    // thread count.
    // (A face's w·V is rounded once and used for both sums, not fused into
    // either.)
    auto sum_on = [&](const FaceStencil& on, const std::vector<double>& u, std::vector<double>& solid,
                      std::vector<double>& momentum) {
        for (int p = 0; p < grains.n_interior; ++p) {
            const double v = s.volume[p], up = u[p];
            for (int c = 0; c < 4; ++c) {
                const int f = on.face[c][p];
                const double wv = on.weight[c][p] * v;
                solid[f] += wv;
                momentum[f] += wv * up;
            }
        }
    };
    sum_on(s.z_faces, grains.vz, zs, uz);
    if (nx > 1) sum_on(s.x_faces, grains.vx, xs, ux);
    faces.top_velocity = wall.held ? 0.0 : wall.vz;
}

void compact_deposit(const FluidGrid& grid, const Grains& grains, const TopWall& wall, const GrainStencils& s,
                     FaceDeposit& faces, std::vector<double>& q) {
    const int nx = grid.nx, nz = grid.nz;
    // The raw sums first (what the drag reads), then the bounded solids and
    // the face velocities from them.
    compact_face_sums(grid, grains, wall, s, faces);
    const std::vector<double>& zs = faces.z_volume;
    const std::vector<double>& xs = faces.x_volume;
    const std::vector<double>& uz = faces.z_momentum;
    const std::vector<double>& ux = faces.x_momentum;
    // U_f = Σ w V u / S_f: a rigid motion is the same velocity on every face,
    // so it compresses nothing. The wall faces move with the walls. The raw
    // sums, before the bound, are what a grain's drag is relative to.
    const double dx = grid.dx(), v_top = faces.top_velocity;
    const int bottom = bottom_wall_face(grid);
    faces.z_solid.resize(zs.size());
    faces.z_velocity.resize(zs.size());
    for (int f = 0; f <= nz; ++f)
        for (int i = 0; i < nx; ++i) {
            const int k = f * nx + i;
            const double solid = std::max(zs[k], min_solid(dx * grid.dz()));
            faces.z_solid[k] = solid;
            faces.z_velocity[k] = f <= bottom ? 0.0 : f == nz ? v_top : uz[k] / solid;
        }
    // A cell grid's row 0 is the reservoir's, with no area and no grains.
    const int first_row = grid.cells() ? 1 : 0;
    faces.x_solid.resize(xs.size());
    faces.x_velocity.resize(xs.size());
    for (int j = 0; j < nz; ++j)
        for (int i = 0; i < nx; ++i) {
            const int k = grid.index(i, j);
            const double solid = std::max(xs[k], min_solid(dx * (j < first_row ? grid.dz() : grid.row_height(j))));
            faces.x_solid[k] = solid;
            faces.x_velocity[k] = nx > 1 && j >= first_row ? ux[k] / solid : 0.0;
        }
    q.assign(grid.size(), 0.0);
    for (int j = first_row; j < nz; ++j)
        for (int i = 0; i < nx; ++i) {
            const int left = i == 0 ? nx - 1 : i - 1;
            const std::vector<double>& vz = faces.z_velocity;
            const std::vector<double>& vx = faces.x_velocity;
            double qk = dx * (vz[(j + 1) * nx + i] - vz[j * nx + i]);
            if (nx > 1) qk += grid.row_height(j) * (vx[grid.index(i, j)] - vx[grid.index(left, j)]);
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
// deposit gave those faces: what the force reads from the face gradients.
struct AtGrain {
    double x, z;
};

AtGrain at_grain(const GrainStencils& s, int p, const std::vector<double>& on_z, const std::vector<double>& on_x) {
    const FaceStencil& zf = s.z_faces;
    const double fx = s.fx[p], wu = zf.upper[p];
    const double at_z = (1 - wu) * ((1 - fx) * on_z[zf.face[0][p]] + fx * on_z[zf.face[1][p]]) +
                        wu * ((1 - fx) * on_z[zf.face[2][p]] + fx * on_z[zf.face[3][p]]);
    double at_x = 0.0;
    if (!s.x_faces.upper.empty()) {
        const FaceStencil& xf = s.x_faces;
        const double fz = s.fz[p], xr = xf.upper[p];
        at_x = (1 - fz) * ((1 - xr) * on_x[xf.face[0][p]] + xr * on_x[xf.face[1][p]]) +
               fz * ((1 - xr) * on_x[xf.face[2][p]] + xr * on_x[xf.face[3][p]]);
    }
    return {at_x, at_z};
}
}  // namespace

template <bool Hold>
void compact_grain_forces(const FaceGradients& g, const GrainStencils& s, int begin, int end, double* fx,
                          double* fz) {
    for (int p = begin; p < end; ++p) {
        const AtGrain e = at_grain(s, p, g.gz, g.gx);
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

template void compact_grain_forces<true>(const FaceGradients&, const GrainStencils&, int, int, double*, double*);
template void compact_grain_forces<false>(const FaceGradients&, const GrainStencils&, int, int, double*, double*);

double compact_wall_force(const FluidGrid& grid, const std::vector<double>& p) {
    double top = 0.0;
    for (int i = 0; i < grid.nx; ++i) top += p[grid.index(i, grid.nz - 1)];
    return top * grid.dx();
}

}  // namespace gouge
