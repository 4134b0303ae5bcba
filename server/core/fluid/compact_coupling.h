#pragma once
// The compact form of the grain–fluid coupling (`fluid.coupling: compact`,
// docs/fluid.md "An odd-even mode of the coupling"). The central form takes
// the solids' divergence from node velocities averaged onto the faces and the
// force from central pressure differences over two spacings, so each node
// couples only to nodes of its own parity and a pressure alternating row to
// row is invisible to the grains. Here both live on the faces between
// neighbouring nodes:
//
//   - the solids' velocity of a face is deposited there, U_f = Σ_i w_if V_i u_i / S_f,
//     with the grain's linear weights between the face centres;
//   - the divergence of node m is the difference of its faces' fluxes,
//     q_m = dx·(U_{z,m+½} − U_{z,m−½}) + h_m·(U_{x,m+½} − U_{x,m−½});
//   - the force on grain i is V_i Σ_f w_if G_f with G_f = (face length)·(P
//     behind − P ahead)/S_f, the compact gradient over one spacing,
//
// so Σ_m P_m q_m = Σ_i u_i·F_i + v_top·F_wall exactly, as in the central
// form, with no null mode. S_f = Σ_i w_if V_i, the solid the face's own
// weights see (bounded below as the porosity clamp bounds nodes), on both
// sides: so a rigid motion is the same U on every face and compresses
// nothing, and the transpose stays exact. (S_f from the nodes' porosity
// instead gave a rigid lift a divergence: half the step of P_inj appeared
// in rows with no flow.) The wall faces carry the walls' velocities (0 at
// the bottom, v_top at the top): grains feel nothing from them, and the top
// wall the top row's pressure over l × d̄. S_f is taken at every fluid step
// with q, and the forces use it only after such a step, so a restored run
// continues bit for bit.
#include <cstdint>
#include <vector>

#include "core/fluid/fluid_grid.h"

namespace gouge {

// What a grain's force needs, per face: force per solid volume [E/d̄]. z faces
// are indexed f·nx + i for f = 0 … nz (0 the bottom wall, nz the top wall,
// f between rows f − 1 and f); x faces j·nx + i, the face right of node (i, j).
struct FaceGradients {
    std::vector<double> gz, gx;
};

// The solid volume S_f behind each face [d̄³], indexed as FaceGradients.
struct FaceDeposit {
    std::vector<double> z_solid, x_solid;
    // What a grain's drag is relative to: per face the grains' Σ w V u
    // [d̄⁴/t0] and Σ w V [d̄³] without the bound on the solid (z faces: u_z,
    // x faces: u_x); the wall faces move with the walls (0 at the bottom,
    // top_velocity at the top).
    std::vector<double> z_momentum, z_volume, x_momentum, x_volume;
    double top_velocity = 0.0;
    // The faces' solid velocities U_f (walls' at theirs), what q is taken from.
    std::vector<double> z_velocity, x_velocity;
};

// The faces' raw sums alone (z_momentum, z_volume, x_momentum, x_volume,
// top_velocity): what the drag reads between fluid steps. Here and below,
// `stencils` are located with their faces (locate_grains, faces true).
void compact_face_sums(const FluidGrid& grid, const Grains& grains, const TopWall& wall,
                       const GrainStencils& stencils, FaceDeposit& faces);

// The grains on the faces, and the divergence q of each node's control area
// [d̄²/t0] from their face velocities (in place of deposit_grains' central q).
void compact_deposit(const FluidGrid& grid, const Grains& grains, const TopWall& wall,
                     const GrainStencils& stencils, FaceDeposit& faces, std::vector<double>& q);

// The face gradients of `pressure` with the face solids of the last deposit.
void compact_gradients(const FluidGrid& grid, const std::vector<double>& pressure, const FaceDeposit& faces,
                       FaceGradients& out);

// −V_i/(1 − φ)·∇P on grains [begin, end) of `stencils` in compact form: added
// to fx/fz (Hold false) or stored there (Hold true, the forces held to the
// next fluid step), indexed by grain.
template <bool Hold>
void compact_grain_forces(const FaceGradients& g, const GrainStencils& stencils, int begin, int end, double* fx,
                          double* fz);

// The top wall's share: Σ_i P(i, top row)·dx [E·d̄].
double compact_wall_force(const FluidGrid& grid, const std::vector<double>& pressure);

}  // namespace gouge
