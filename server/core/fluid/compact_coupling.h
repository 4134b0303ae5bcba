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
};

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
void compact_grain_forces(const FluidGrid& grid, const FaceGradients& g, const GrainStencils& stencils, int begin,
                          int end, double* fx, double* fz);

// Darcy's drag on each grain's motion relative to the solid around it
// (`fluid.grain_drag`, docs/fluid.md "The drag a grain meets among its
// neighbours"): the mean seepage force above moves the solid as a whole; a
// grain moving through it at u_i − U_i meets the fluid's resistance γ_i·V_i
// (`drag` per node [E·t0/d̄²], bilinear at the grain),
// as the force that relaxes the relative velocity of the grain and that
// solid exactly over one step, as for two bodies of reduced mass μ_i:
// rate_i = μ_i/dt·(1 − exp(−γ_i·V_i·dt/μ_i)), γ_i·V_i at small γ_i·dt/μ_i
// and stable at any, since a low permeability makes γ large. U_i is the
// velocity of the solid around grain i: the other grains' mean velocity on
// its faces, each face weighted by its share of it,
// U = Σ_f w_if (M_f − w_if V_i u_i) / Σ_f w_if (S_f − w_if V_i) (M, S the
// faces' Σ w V u and Σ w V). The grain itself is left out: on a 1 d̄ grid a
// face holds about one grain, and a mean that counted it would follow it and
// take most of its drag away (docs/fluid.md, "The drag a grain meets among
// its neighbours"). Wall faces count as solid moving with their wall; U is
// zero where no other grain shares a face.
//
// compact_drag_with_reaction: that drag on every interior grain with its
// reaction on the solid around it: grain p loses R_p = rate_p·(u_p − U_p)
// and each grain j on p's faces gains its share of R_p, the weight U_p gave
// its velocity (a wall face's share goes to its wall). So the drag moves
// momentum between grains and makes none, as the fluid squeezed past a
// grain pushes the grains around it, and it only dissipates: its power is
// −Σ_p rate_p·|u_p − U_p|². Into fx/fz (indexed by grain, overwritten);
// returns the top wall's z share [E·d̄²] (the fixed bottom wall's is not
// kept). Serial, in grain order, so the sums do not depend on the thread
// count.
double compact_drag_with_reaction(const FluidGrid& grid, const FaceDeposit& faces, const GrainStencils& stencils,
                                  const std::vector<double>& drag, const Grains& grains, double dt,
                                  std::vector<double>& fx, std::vector<double>& fz);

// The drag's parts for grains [begin, end), indexed by grain (columns sized
// by the caller): the rate along each axis [m̄/t0] (μ differs with the
// solid each axis's faces hold) and U_p [d̄/t0]: what the tests check the
// solid around a grain and the drag's power against.
struct DragTerms {
    std::vector<double> rate_x, rate_z, solid_vx, solid_vz;
};
void compact_drag_terms(const FluidGrid& grid, const FaceDeposit& faces, const GrainStencils& stencils,
                        const std::vector<double>& drag, const Grains& grains, double dt, int begin, int end,
                        DragTerms& out);

// The top wall's share: Σ_i P(i, top row)·dx [E·d̄].
double compact_wall_force(const FluidGrid& grid, const std::vector<double>& pressure);

}  // namespace gouge
