#include "core/fluid/fluid_grid.h"

#include <algorithm>
#include <cmath>

#include "core/fluid/compact_faces.h"
#include "core/fluid/permeability.h"

namespace gouge {

namespace {
// Four doubles added as one (GCC/Clang vector extension): a grain's volume,
// area and volume-weighted velocity go to each of its four nodes in one
// vector add instead of four scalar read-modify-writes.
typedef double Quad __attribute__((vector_size(32)));

// Free functions on raw columns (see integrate.h): GCC vectorises them.
void locate_columns(int n, int nx, int nz, bool cells, double x_scale, double z0, double z_scale,
                    const double* __restrict x, const double* __restrict z,
                    const double* __restrict radius, int* __restrict k00, int* __restrict k10,
                    int* __restrict column, int* __restrict row, double* __restrict fx, double* __restrict fz,
                    double* __restrict across, double* __restrict volume) {
    const double cols = nx, inv_cols = 1.0 / nx, top = nz - 1;
    // Row coordinates: wall rows sit at 0 … nz−1 in units of dz from the
    // bottom face; a cell grid's centres at ½ … nz − 3/2, rows 1 … nz−1.
    const double shift = cells ? 0.5 : 0.0, lowest = cells ? 1.0 : 0.0;
    for (int p = 0; p < n; ++p) {
        // Periodic: into [0, nx]. floor() does not vectorise (GCC 12), so the
        // turn count is truncated and corrected for negative x. Grains are
        // wrapped at every neighbour build, so it is a small integer.
        double sx = x[p] * x_scale;
        const double turns = sx * inv_cols;
        int w = static_cast<int>(turns);
        w -= turns < w;
        sx -= cols * w;
        sx = std::max(sx, 0.0);  // (rounding of the product above)
        const int i = std::min(static_cast<int>(sx), nx - 1);
        const double t = std::clamp((z[p] - z0) * z_scale, 0.0, top);
        const double sz = std::clamp(t + shift, lowest, top);
        const int j = std::min(static_cast<int>(sz), nz - 2);
        fx[p] = sx - i;
        fz[p] = sz - j;
        across[p] = t;
        k00[p] = j * nx + i;
        k10[p] = j * nx + i + 1 - (i + 1 == nx) * nx;  // periodic right neighbour
        column[p] = i;
        row[p] = j;
        const double r = radius[p];
        volume[p] = (4.0 / 3.0) * M_PI * r * r * r;  // sphere volume pi·d³/6
    }
}

// Bilinear scatter: not vectorisable across grains (neighbours share nodes),
// so each node's four sums are one vector. Consecutive grains (sorted in space
// by the neighbour build) mostly hit the same nodes; round-robin over
// kDepositCopies copies of the sums (stride `stride`) keeps their
// read-modify-writes from waiting on each other.
constexpr int kDepositCopies = 4;

// The porosity a node sees is a grain-weighted average over an area, and its
// width must not be the grid's: the permeability law is convex, so a
// narrower average's noise raises the mean k, and the layer's diffusion time
// fell by a quarter from a 2 d̄ grid to a 1 d̄ one with nothing else changed
// (docs/fluid.md, "A deposit as wide as a grain's neighbourhood"). On a cell
// grid the deposit is widened to a fixed variance per direction, that of
// the bilinear hat of a 2 d̄ grid, (2 d̄)²/6, by passes of the binomial
// filter (¼, ½, ¼), each adding half a spacing squared: one pass at 1 d̄,
// none at 1.5 d̄ and above. It conserves the sums (mirrored at the walls,
// periodic in x), so the grid's solid volume is the grains'.
constexpr double kDepositVariance = 4.0 / 6.0;  // [d̄²]

int filter_passes(double spacing) {
    const double hat = spacing * spacing / 6.0;
    return std::max(0, static_cast<int>(std::lround((kDepositVariance - hat) / (0.5 * spacing * spacing))));
}

// One binomial pass along x (periodic) or z (rows first..nz−1, mirrored at both ends).
void filter_x(std::vector<Quad>& v, std::vector<Quad>& scratch, int nx, int first, int nz) {
    if (nx < 3) return;
    scratch = v;
    for (int j = first; j < nz; ++j)
        for (int i = 0; i < nx; ++i) {
            const int k = j * nx + i;
            const int left = j * nx + (i == 0 ? nx - 1 : i - 1), right = j * nx + (i + 1 == nx ? 0 : i + 1);
            v[k] = 0.25 * scratch[left] + 0.5 * scratch[k] + 0.25 * scratch[right];
        }
}

void filter_z(std::vector<Quad>& v, std::vector<Quad>& scratch, int nx, int first, int nz) {
    if (nz - first < 2) return;
    scratch = v;
    for (int j = first; j < nz; ++j)
        for (int i = 0; i < nx; ++i) {
            const int k = j * nx + i;
            const int below = j == first ? k : k - nx, above = j + 1 == nz ? k : k + nx;
            v[k] = 0.25 * scratch[below] + 0.5 * scratch[k] + 0.25 * scratch[above];
        }
}

void deposit_columns(int n, int nx, int stride, const int* __restrict k00,
                     const int* __restrict k10, const double* __restrict fx,
                     const double* __restrict fz, const double* __restrict volume,
                     const double* __restrict radius, const double* __restrict vx,
                     const double* __restrict vz, Quad* __restrict all_sums) {
    for (int p = 0; p < n; ++p) {
        Quad* __restrict sums = all_sums + (p % kDepositCopies) * stride;
        const double v = volume[p], r = radius[p], gx = fx[p], gz = fz[p];
        const Quad q = {v, M_PI * r * r, v * vx[p], v * vz[p]};  // area: disc in the plane
        const Quad lower = (1 - gz) * q, upper = gz * q;
        sums[k00[p]] += (1 - gx) * lower;
        sums[k10[p]] += gx * lower;
        sums[k00[p] + nx] += (1 - gx) * upper;
        sums[k10[p] + nx] += gx * upper;
    }
}
}  // namespace

FluidGrid FluidGrid::build(double length, double z0, double height, double spacing, GridLayout layout) {
    FluidGrid g;
    g.layout = layout;
    g.nx = std::max(1, static_cast<int>(std::lround(length / spacing)));
    // A cell grid needs two cells: a stencil spans two rows of centres.
    g.nz = 1 + std::max(layout == GridLayout::cells ? 2 : 1, static_cast<int>(std::lround(height / spacing)));
    g.length = length;
    g.z0 = z0;
    g.height = height;
    return g;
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

namespace {
void resize_faces(FaceStencil& f, int n) {
    for (int c = 0; c < 4; ++c) f.face[c].resize(n), f.weight[c].resize(n);
    f.upper.resize(n);
}

// The face stencils on columns, free functions with restrict so that GCC
// vectorises them (compact_faces.h's spans, written out without branches).
// z faces of a cell grid: face f (1 ≤ f ≤ nz) lies f − 1 cell heights above
// the bottom face.
void place_z_on_cells(int n, int nx, int nz, const double* __restrict across, const int* __restrict column,
                      const double* __restrict fx, int* __restrict f0, int* __restrict f1, int* __restrict f2,
                      int* __restrict f3, double* __restrict w0, double* __restrict w1, double* __restrict w2,
                      double* __restrict w3, double* __restrict up) {
    for (int p = 0; p < n; ++p) {
        const int f = std::min(1 + static_cast<int>(across[p]), nz - 1);
        const double wu = across[p] - (f - 1), wl = 1 - wu, cx = fx[p];
        const int i = column[p], right = i + 1 == nx ? 0 : i + 1, lower = f * nx, upper = lower + nx;
        f0[p] = lower + i, w0[p] = wl * (1 - cx);
        f1[p] = lower + right, w1[p] = wl * cx;
        f2[p] = upper + i, w2[p] = wu * (1 - cx);
        f3[p] = upper + right, w3[p] = wu * cx;
        up[p] = wu;
    }
}

// x faces: face i right of column i, at i + ½, periodic (more than one column).
void place_x(int n, int nx, const int* __restrict column, const int* __restrict row, const double* __restrict fx,
             const double* __restrict fz, int* __restrict f0, int* __restrict f1, int* __restrict f2,
             int* __restrict f3, double* __restrict w0, double* __restrict w1, double* __restrict w2,
             double* __restrict w3, double* __restrict up) {
    for (int p = 0; p < n; ++p) {
        const double t = (column[p] + fx[p]) - 0.5;  // ≥ −0.5: the truncation, or −1
        const int f = t < 0.0 ? -1 : static_cast<int>(t);
        const double xr = t - f, xl = 1 - xr, cz = fz[p];
        const int lower = f < 0 ? f + nx : f, right = lower + 1 == nx ? 0 : lower + 1;
        const int at = row[p] * nx, above = at + nx;
        f0[p] = at + lower, w0[p] = (1 - cz) * xl;
        f1[p] = at + right, w1[p] = (1 - cz) * xr;
        f2[p] = above + lower, w2[p] = cz * xl;
        f3[p] = above + right, w3[p] = cz * xr;
        up[p] = xr;
    }
}

// Wall rows' z faces (compact_faces::wall_row_z_faces; the half-long end
// intervals are branches, and this layout is not the default's).
void place_z_on_wall_rows(const FluidGrid& grid, GrainStencils& s, int b, int e) {
    using namespace compact_faces;
    const int nx = grid.nx;
    FaceStencil& zf = s.z_faces;
    for (int p = b; p < e; ++p) {
        const Place c = place_of(s, p, nx);
        const Span z = wall_row_z_faces(s.across[p], grid.nz);
        const int lower = z.lower * nx, upper = lower + nx;
        const double wu = z.upper_weight, wl = 1 - wu;
        zf.face[0][p] = lower + c.i, zf.weight[0][p] = wl * (1 - c.fx);
        zf.face[1][p] = lower + c.right, zf.weight[1][p] = wl * c.fx;
        zf.face[2][p] = upper + c.i, zf.weight[2][p] = wu * (1 - c.fx);
        zf.face[3][p] = upper + c.right, zf.weight[3][p] = wu * c.fx;
        zf.upper[p] = wu;
    }
}

// Grains [b, e) on their faces along z (faces f·nx + i for f = 0 … nz,
// compact_coupling.h) and, with more than one column, along x (j·nx + i, the
// face right of node (i, j)).
void place_on_faces(const FluidGrid& grid, GrainStencils& s, int b, int e) {
    FaceStencil& z = s.z_faces;
    if (grid.cells())
        place_z_on_cells(e - b, grid.nx, grid.nz, s.across.data() + b, s.column.data() + b, s.fx.data() + b,
                         z.face[0].data() + b, z.face[1].data() + b, z.face[2].data() + b, z.face[3].data() + b,
                         z.weight[0].data() + b, z.weight[1].data() + b, z.weight[2].data() + b,
                         z.weight[3].data() + b, z.upper.data() + b);
    else
        place_z_on_wall_rows(grid, s, b, e);
    if (grid.nx == 1) return;
    FaceStencil& x = s.x_faces;
    place_x(e - b, grid.nx, s.column.data() + b, s.row.data() + b, s.fx.data() + b, s.fz.data() + b,
            x.face[0].data() + b, x.face[1].data() + b, x.face[2].data() + b, x.face[3].data() + b,
            x.weight[0].data() + b, x.weight[1].data() + b, x.weight[2].data() + b, x.weight[3].data() + b,
            x.upper.data() + b);
}
}  // namespace

void locate_grains(const FluidGrid& grid, const Grains& g, GrainStencils& out, ThreadPool* pool, bool faces) {
    const int n = g.n_interior;
    out.k00.resize(n);
    out.k10.resize(n);
    out.column.resize(n);
    out.row.resize(n);
    out.fx.resize(n);
    out.fz.resize(n);
    out.across.resize(n);
    out.volume.resize(n);
    auto body = [&](int b, int e) {
        locate_columns(e - b, grid.nx, grid.nz, grid.cells(), grid.nx / grid.length, grid.z0,
                       (grid.nz - 1) / grid.height, g.x.data() + b, g.z.data() + b, g.radius.data() + b,
                       out.k00.data() + b, out.k10.data() + b, out.column.data() + b, out.row.data() + b,
                       out.fx.data() + b, out.fz.data() + b, out.across.data() + b, out.volume.data() + b);
        if (faces) place_on_faces(grid, out, b, e);
    };
    if (faces) resize_faces(out.z_faces, n), resize_faces(out.x_faces, grid.nx > 1 ? n : 0);
    // The serial deposit reads the stencils next: what another core wrote it
    // must fetch from that core's cache, which on a 4k layer cost more (locate
    // 4 us on one thread, 10 us on two, and the deposit 3 us more) than the
    // loop saves. So only long ranges are split.
    constexpr int kMinGrainsPerPart = 8192;
    parallel_ranges_or_serial(pool, n, body, kMinGrainsPerPart);
}

void deposit_grains(const FluidGrid& grid, const Grains& g, const TopWall& wall,
                    const GrainStencils& s, GridDeposit& out, bool central_divergence) {
    const int n = grid.size();
    static thread_local std::vector<Quad> sums;
    sums.assign(static_cast<std::size_t>(kDepositCopies) * n, Quad{0, 0, 0, 0});
    deposit_columns(g.n_interior, grid.nx, n, s.k00.data(), s.k10.data(), s.fx.data(), s.fz.data(),
                    s.volume.data(), g.radius.data(), g.vx.data(), g.vz.data(), sums.data());
    out.phi.resize(n);
    out.phi2.resize(n);
    out.ux.resize(n);
    out.uz.resize(n);
    for (int k = 0; k < n; ++k)
        for (int copy = 1; copy < kDepositCopies; ++copy) sums[k] += sums[copy * n + k];
    const int first_row = grid.cells() ? 1 : 0;  // a cell grid's row 0 owns no area
    if (grid.cells()) {
        static thread_local std::vector<Quad> scratch;
        sums.resize(n);
        for (int pass = filter_passes(grid.dx()); pass > 0; --pass) filter_x(sums, scratch, grid.nx, first_row, grid.nz);
        for (int pass = filter_passes(grid.dz()); pass > 0; --pass) filter_z(sums, scratch, grid.nx, first_row, grid.nz);
    }
    for (int j = first_row; j < grid.nz; ++j) {
        const double inv_cell = 1.0 / grid.node_area(j);  // × d̄ of depth for volumes
        for (int i = 0; i < grid.nx; ++i) {
            const int k = grid.index(i, j);
            const Quad t = sums[k];  // volume, area, volume·vx, volume·vz
            const double inv_v = t[0] > 0 ? 1.0 / t[0] : 0.0;
            out.ux[k] = t[2] * inv_v;
            out.uz[k] = t[3] * inv_v;
            out.phi[k] = std::clamp(1.0 - t[0] * inv_cell, kPhiMin, kPhiMax);
            out.phi2[k] = std::clamp(1.0 - t[1] * inv_cell, kPhi2Min, kPhi2Max);
        }
    }
    if (grid.cells())
        for (int i = 0; i < grid.nx; ++i) {
            const int k = grid.index(i, 0), above = grid.index(i, 1);
            out.phi[k] = out.phi[above];
            out.phi2[k] = out.phi2[above];
            out.ux[k] = 0.0;
            out.uz[k] = 0.0;
        }
    if (!central_divergence) return;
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
