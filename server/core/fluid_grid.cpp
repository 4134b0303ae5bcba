#include "core/fluid_grid.h"

#include <algorithm>
#include <cmath>

#include "core/permeability.h"

namespace gouge {

FluidGrid FluidGrid::build(double length, double z0, double height, double spacing) {
    FluidGrid g;
    g.nx = std::max(1, static_cast<int>(std::lround(length / spacing)));
    g.nz = 1 + std::max(1, static_cast<int>(std::lround(height / spacing)));
    g.length = length;
    g.z0 = z0;
    g.height = height;
    return g;
}

void locate_grains(const FluidGrid& grid, const Grains& g, std::vector<FluidGrid::Stencil>& out) {
    out.resize(g.n_interior);
    for (int p = 0; p < g.n_interior; ++p) out[p] = grid.locate(g.x[p], g.z[p]);
}

double bottom_face_z(const Grains& g) {
    double sum = 0.0;
    for (int k = 0; k < g.n_bottom; ++k) sum += g.z[g.bottom_begin() + k];
    return (g.n_bottom ? sum / g.n_bottom : 0.0) + 0.5;
}

double top_face_z(const TopWall& wall) {
    double sum = 0.0;
    for (double dz : wall.grain_dz) sum += dz;
    return wall.z + (wall.grain_dz.empty() ? 0.0 : sum / wall.grain_dz.size()) - 0.5;
}

void deposit_grains(const FluidGrid& grid, const Grains& g, const TopWall& wall,
                    const std::vector<FluidGrid::Stencil>& stencils, GridDeposit& out) {
    const int n = grid.size();
    // Interleaved accumulators: one grain touches 4 nodes × 32 bytes, not 16 arrays.
    struct Sum {
        double volume, area, mvx, mvz;
    };
    static thread_local std::vector<Sum> sums;
    sums.assign(n, Sum{0, 0, 0, 0});
    for (int p = 0; p < g.n_interior; ++p) {
        const FluidGrid::Stencil& s = stencils[p];
        const double r = g.radius[p];
        const double v = (4.0 / 3.0) * M_PI * r * r * r;  // sphere volume pi·d³/6
        const double a = M_PI * r * r;                    // disc area in the plane
        const double vvx = v * g.vx[p], vvz = v * g.vz[p];
        const int k00 = grid.index(s.i0, s.j0), k10 = grid.index(s.i1, s.j0);
        const int k[4] = {k00, k10, k00 + grid.nx, k10 + grid.nx};
        const double w[4] = {(1 - s.fx) * (1 - s.fz), s.fx * (1 - s.fz), (1 - s.fx) * s.fz,
                             s.fx * s.fz};
        for (int c = 0; c < 4; ++c) {
            Sum& t = sums[k[c]];
            t.volume += w[c] * v;
            t.area += w[c] * a;
            t.mvx += w[c] * vvx;
            t.mvz += w[c] * vvz;
        }
    }
    out.phi.resize(n);
    out.phi2.resize(n);
    out.ux.resize(n);
    out.uz.resize(n);
    for (int j = 0; j < grid.nz; ++j) {
        const double inv_cell = 1.0 / grid.node_area(j);  // × d̄ of depth for volumes
        for (int i = 0; i < grid.nx; ++i) {
            const int k = grid.index(i, j);
            const Sum& t = sums[k];
            const double inv_v = t.volume > 0 ? 1.0 / t.volume : 0.0;
            out.ux[k] = t.mvx * inv_v;
            out.uz[k] = t.mvz * inv_v;
            out.phi[k] = std::clamp(1.0 - t.volume * inv_cell, kPhiMin, kPhiMax);
            out.phi2[k] = std::clamp(1.0 - t.area * inv_cell, kPhi2Min, kPhi2Max);
        }
    }
    // Impermeable wall faces: the solid's normal velocity there is the wall's.
    const double v_top = wall.held ? 0.0 : wall.vz;
    for (int i = 0; i < grid.nx; ++i) {
        out.uz[grid.index(i, 0)] = 0.0;
        out.uz[grid.index(i, grid.nz - 1)] = v_top;
    }
    // Finite-volume divergence: face velocities are means of the two nodes, the
    // outer faces of the boundary rows carry the wall velocities. Sums telescope.
    out.q.assign(n, 0.0);
    const double dx = grid.dx();
    for (int j = 0; j < grid.nz; ++j) {
        const double hj = grid.row_height(j);
        for (int i = 0; i < grid.nx; ++i) {
            const int k = grid.index(i, j);
            const int right = grid.index(i + 1 == grid.nx ? 0 : i + 1, j);
            const int left = grid.index(i == 0 ? grid.nx - 1 : i - 1, j);
            double qk = grid.nx > 1 ? 0.5 * hj * (out.ux[right] - out.ux[left]) : 0.0;
            const double up = j + 1 < grid.nz ? 0.5 * (out.uz[k] + out.uz[k + grid.nx]) : v_top;
            const double down = j > 0 ? 0.5 * (out.uz[k] + out.uz[k - grid.nx]) : 0.0;
            qk += dx * (up - down);
            out.q[k] = qk;
        }
    }
}

}  // namespace gouge
