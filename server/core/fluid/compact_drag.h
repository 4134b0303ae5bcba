#pragma once
// Darcy's drag on each grain's motion relative to the solid around it
// (`fluid.grain_drag`, docs/fluid.md "The drag a grain meets among its
// neighbours"): the compact coupling's seepage force moves the solid as a
// whole; a grain moving through it at u_p − U_p meets the fluid's resistance
// γ_p·V_p (`drag` per node [E·t0/d̄²], bilinear at the grain).
//
// U_p is the velocity of the solid around grain p: the other grains' mean
// velocity on its faces, each face weighted by its share of it,
// U = Σ_f w_pf (M_f − w_pf V_p u_p) / Σ_f w_pf (S_f − w_pf V_p) (M, S the
// faces' Σ w V u and Σ w V of the deposit). The grain itself is left out: on
// a 1 d̄ grid a face holds about one grain, and a mean that counted it would
// follow it and take most of its drag away. Wall faces count as solid moving
// with their wall; U is zero where no other grain shares a face.
//
// The drag relaxes the relative velocity of the grain and that solid, two
// bodies of reduced mass μ_p = m_p·D_p/(V_p + D_p) (D_p the denominator
// above, the solid its reaction is shared by), exactly over the step dt:
// rate_p = μ/dt·(1 − exp(−γV·dt/μ)). That is γV where γV·dt
// ≪ μ, and at a low permeability, where γ is huge, μ/dt: grain and solid
// meet within the interval and neither overshoots, at any k_c. The
// exponential is a 12-term sum, to 2.5e-5 of it and never above
// (relaxed_share): a call per grain and axis was a sixth of the wet step;
// backward Euler, γV·μ/(μ + γV·dt), has the same limits but is 20 % weak
// near γV·dt = μ, and raised the consolidation test's misses by 0.003
// (docs/accuracy.md).
//
// The reaction: grain p loses R_p = rate_p·(u_p − U_p) and each grain j on
// p's faces gains its share of R_p, the weight U_p gave its velocity (a wall
// face's share goes to its wall). So the drag moves momentum between grains
// and makes none, as the fluid squeezed past a grain pushes the grains around
// it, and it only dissipates: its power is −Σ_p rate_p·|u_p − U_p|².
#include <array>
#include <vector>

#include "core/fluid/compact_coupling.h"

namespace gouge {

// (1 − e^(−x))/x, what share of γV the exact relaxation over x = γV·dt/μ
// keeps, with e^x as its Taylor sum to x¹²/12!: (T − 1)/(x·T), in one
// division and no call, so that the drag's loop vectorises. T is below e^x,
// so the share is below the exact one (never an overshoot) by at most
// 2.5e-5 of it (at x ≈ 7; 4e-11 at x = 1, rounding below 0.1); past x = 50
// it is 1/x, as exact as e^(−50) allows.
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

// The drag's parts, indexed by grain: the rate along each axis [m̄/t0] (μ
// differs with the solid each axis's faces hold) and U_p [d̄/t0]: what the
// tests check the solid around a grain and the drag's power against.
struct DragTerms {
    std::vector<double> rate_x, rate_z, solid_vx, solid_vz;
};

class GrainDrag {
  public:
    // The drag with its reaction on every interior grain (`stencils` located
    // with their faces), relaxing over dt, into fx/fz (indexed by grain, overwritten); returns the top wall's z
    // share [E·d̄²] (the fixed bottom wall's is not kept). Serial, in grain
    // order, so the sums do not depend on the thread count.
    double apply(const FluidGrid& grid, const FaceDeposit& faces, const GrainStencils& stencils,
                 const std::vector<double>& drag, const Grains& grains, double dt, std::vector<double>& fx,
                 std::vector<double>& fz);
    // The last apply()'s parts.
    DragTerms terms() const;

  private:
    // One axis (z: its faces include the walls'; x: none do), in columns so
    // that the passes over the grains are loops without branches: what each
    // face offers the solid around a grain, and per grain what the passes
    // hand on (each grain's faces and weights are its stencils').
    // Per face along an axis, in one cache line's half for the gathers: the
    // momentum and volume it offers the solid around a grain, 1 where a
    // grain's own share is taken out of it (0 on a wall's face), and the
    // reaction owed to it.
    struct Face {
        double momentum, volume, own, owed;
    };
    struct Axis {
        std::vector<Face> faces;
        std::vector<double> own_square, momentum, around, rate, solid_v, share;
    };
    // Along one axis, its grains' faces `on`: the drag into force (added),
    // its reaction owed to each face.
    void drag_along(Axis& a, const FaceStencil& on, const GrainStencils& s, const Grains& grains,
                    const double* velocity, double dt, std::vector<double>& force);

    Axis z_, x_;
    std::vector<double> coefficient_;  // γ_p·V_p [E·t0·d̄]
    bool has_x_ = false;
};

}  // namespace gouge
