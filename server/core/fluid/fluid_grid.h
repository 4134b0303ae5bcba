#pragma once
// The pore-fluid grid (SPEC §4, docs/fluid.md): rows of nodes between the two
// wall faces, periodic in x. The node count is fixed when the grid is built and
// the rows stretch with the top wall (dz = h/(nz−1) in both layouts). Row 0 is
// the reservoir's: held at P_inj when the bottom drains. Two layouts:
//
//   - cells (the default): row 0 lies on the bottom wall face and owns no
//     area; rows 1 … nz−1 are the centres of nz−1 cells of height dz filling
//     the layer. The reservoir reaches the first cell only through the wall
//     face, half a cell from its centre: pressure enters the layer by flow.
//   - wall_rows (the layout of the central coupling): row j at j·dz, row 0 on
//     the bottom face and row nz−1 on the top face, each owning half a cell.
//     The held row 0 then owns the layer's lowest half cell, whose pressure
//     jumps with P_inj with no flow at all (docs/fluid.md, "Where the
//     reservoir meets the layer").
//
// Each node owns a control area dx·row_height: deposits, divergences and
// fluxes are integrals over these areas, so sums over the grid are exact
// balances.
#include <array>
#include <vector>

#include "core/fluid/grid_layout.h"
#include "core/grains/grains.h"
#include "core/parallel/thread_pool.h"
#include "core/grains/walls.h"

namespace gouge {

struct FluidGrid {
    int nx = 0, nz = 0;  // node counts (nz includes row 0)
    GridLayout layout = GridLayout::wall_rows;  // the scene's choice; unsaid, wall rows
    double length = 0;   // periodic length l [d̄]
    double z0 = 0;       // bottom wall face [d̄]
    double height = 0;   // distance from the bottom face to the top face [d̄]

    // nx = round(l/spacing), nz − 1 = round(h/spacing), at least 1 and 2 (a
    // cell grid at least 2 cells).
    static FluidGrid build(double length, double z0, double height, double spacing,
                           GridLayout layout = GridLayout::wall_rows);

    bool cells() const { return layout == GridLayout::cells; }
    int size() const { return nx * nz; }
    int index(int i, int j) const { return j * nx + i; }
    double dx() const { return length / nx; }
    double dz() const { return height / (nz - 1); }
    // Height of row j's control area: dz; none for a cell grid's row 0, half
    // of dz on the two boundary rows of wall rows.
    double row_height(int j) const {
        if (cells()) return j == 0 ? 0.0 : dz();
        return (j == 0 || j == nz - 1) ? 0.5 * dz() : dz();
    }
    double node_area(int j) const { return dx() * row_height(j); }
    // Height of row j above the bottom face [d̄].
    double row_z(int j) const { return cells() ? (j == 0 ? 0.0 : (j - 0.5) * dz()) : j * dz(); }
    double node_z(int j) const { return z0 + row_z(j); }
    // Distance from row j to row j + 1 [d̄]: what the flow between them crosses.
    double gap_above(int j) const { return (cells() && j == 0) ? 0.5 * dz() : dz(); }
};

// Bottom face and top face of a layer, with the conventions of observe.h
// (wall faces half a mean diameter inside the wall rows).
double bottom_face_z(const Grains& grains);
double top_face_z(const TopWall& wall);

// Where each interior grain sits on the grid, as columns (one entry per
// interior grain, in grain order) so that the per-grain passes vectorise:
// its cell's lower-left node k00 and lower-right node k10 (periodic in x; the
// upper nodes are k00 + nx and k10 + nx), the bilinear fractions (fx, fz)
// across the cell, and its volume pi·d³/6 (what the deposit and the force
// weigh it by). z is clamped into the grid: centres just outside the faces
// belong to the boundary rows, and on a cell grid centres below the first
// (above the last) row to that row. `across` is the centre's height above the
// bottom face in units of dz, clamped to the layer [0, nz − 1]: where the
// compact coupling's z faces (the wall faces and the faces between cells)
// weigh it.
//
// With the compact coupling's faces (compact_faces.h), each grain's four
// faces along z and along x (x only with more than one column) and their
// weights, placed once where the grain is located: the faces' deposit, the
// pressure force and the drag all read them, and must weigh a grain alike.
struct FaceStencil {
    std::array<std::vector<int>, 4> face;       // lower-left, lower-right, upper-left, upper-right
    std::array<std::vector<double>, 4> weight;  // bilinear, summing to 1
    std::vector<double> upper;                  // the upper pair's weight along the axis
};

struct GrainStencils {
    std::vector<int> k00, k10;
    std::vector<int> column, row;  // the cell's (i, j), for the compact coupling's faces
    std::vector<double> fx, fz, across, volume;
    FaceStencil z_faces, x_faces;  // with faces only
};

// What the grains put on the grid at one instant.
struct GridDeposit {
    std::vector<double> phi;     // mapped 3D porosity, clamped (permeability.h bounds)
    std::vector<double> phi2;    // 2D porosity, clamped
    std::vector<double> ux, uz;  // volume-weighted solid velocity [d̄/t0]
    std::vector<double> q;       // ∫ div(u_s) dA over each node's control area [d̄²/t0]
};

// Bilinear grain-to-node weights of the interior grains; the wall rows are the
// boundaries, not deposited (a cell grid's row 0 takes row 1's values: the
// permeability of the wall face is that of the first cell). On the boundary rows the normal solid velocity is
// that of the wall (impermeable faces), so the grid sum of q is l·(v_top − 0).
// `stencils` holds locate_grains() of the grains at this instant.
// central_divergence false: the porosities and node velocities only, q left
// as it was (the compact coupling takes the divergence on the faces).
void deposit_grains(const FluidGrid& grid, const Grains& grains, const TopWall& wall,
                    const GrainStencils& stencils, GridDeposit& out, bool central_divergence = true);
// On the threads of `pool` when given (each grain is independent). `faces`:
// the compact coupling's face stencils too.
void locate_grains(const FluidGrid& grid, const Grains& grains, GrainStencils& out, ThreadPool* pool = nullptr,
                   bool faces = false);

}  // namespace gouge
