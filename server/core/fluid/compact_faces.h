#pragma once
// Where a grain sits among the compact coupling's faces (compact_coupling.h):
// the two z faces and the two x faces its deposit shares it between, and the
// weights. One definition for the deposit, the force and the drag, which
// must weigh a grain alike (the force is the divergence's transpose, and the
// drag's reaction is shared by the weights the solid around a grain used).
#include <algorithm>

#include "core/fluid/fluid_grid.h"

namespace gouge::compact_faces {

// A grain's two faces along one direction and the weight of the upper one.
struct Span {
    int lower;
    double upper_weight;
};

// Wall rows: face f sits at row coordinate f − ½ for 1 ≤ f ≤ nz − 1; the
// wall faces 0 and nz sit on the boundary rows (0 and nz − 1), so the first
// and last intervals are half long.
inline Span wall_row_z_faces(double sz, int nz) {
    if (sz < 0.5) return {0, sz / 0.5};
    if (sz >= nz - 1.5) return {nz - 1, (sz - (nz - 1.5)) / 0.5};
    const int f = static_cast<int>(sz + 0.5);
    return {f, sz + 0.5 - f};
}

// On a cell grid face f (1 ≤ f ≤ nz) lies f − 1 cell heights above the bottom
// face: face 1 is the bottom wall's, face nz the top wall's, the others lie
// between cells f − 1 and f. `across` is in cell heights, so the faces are
// evenly spaced.
inline Span cell_z_faces(double across, int nz) {
    const int f = std::min(1 + static_cast<int>(across), nz - 1);
    return {f, across - (f - 1)};
}

inline Span z_faces(const FluidGrid& grid, double across) {
    return grid.cells() ? cell_z_faces(across, grid.nz) : wall_row_z_faces(across, grid.nz);
}

// The bottom wall's z face: grains feel nothing from it (the fixed wall takes
// its force) and its solid velocity is the wall's.
inline int bottom_wall_face(const FluidGrid& grid) { return grid.cells() ? 1 : 0; }

// A grain's two x faces (face i is right of column i, at i + ½; periodic)
// and the weight of the right one.
inline Span x_faces(double sx, int nx) {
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

inline Place place_of(const GrainStencils& s, int p, int nx) {
    const int i = s.column[p];
    return {i, s.row[p], i + 1 == nx ? 0 : i + 1, s.fx[p], s.fz[p]};
}

}  // namespace gouge::compact_faces
