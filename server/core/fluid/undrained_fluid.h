#pragma once
// The undrained limit of the pore fluid, for layers whose diffusion time is
// long against the grains' motion (t_diff/ζ_v ≫ 1): on the time of a slip the
// fluid cannot flow, so the layer's pore pressure answers its dilation
// directly, one value for the whole layer; over the diffusion time it leaks to
// the reservoir below. That is the coupled equation (docs/fluid.md)
//     β φ ∂P/∂t = ∇·((k/η)∇P) − ∇·u_s
// integrated over the layer, with the flux through the bottom face taken as
// its slowest mode's (a layer drained below and sealed above relaxes as
// exp(−t/t_diff), t_diff = 4h²/(π²D), D = k/(ηβφ)):
//     dP/dt = −(P − P_inj)/t_diff − (1/(βφ)) (dh/dt)/h.
// A literally undrained layer (no flux at all) would never feel a step of
// P_inj, which is what injection experiments are made of (docs/decisions.md).
//
// A uniform pressure has no gradient, so the grains feel nothing; the top
// wall's face carries P·l, and the contacts carry sigma_n − P: a dilating
// layer sucks its pressure down and is held harder (dilatancy hardening).
// No grid: k, φ and h are the layer's means, and a step costs a dry step's.
// Backward Euler in P: unconditionally stable, and after a step of P_inj with
// the wall held, P stays between its start and P_inj (maximum principle).
#include "core/fluid/fluid_spec.h"
#include "core/fluid/fluid_state.h"
#include "core/fluid/permeability.h"
#include "core/scene/scene.h"
#include "core/fluid/coupling.h"

namespace gouge {

// The layer as the undrained model sees it at one instant.
struct LumpedLayer {
    double height = 0;          // bottom face to top face [d̄]
    double porosity = 0;        // mapped 3D porosity of the whole layer, clamped
    double porosity_2d = 0;     // 2D porosity, clamped
    double permeability = 0;    // k of the scene's law at those porosities [d̄²]
    double diffusivity = 0;     // D = k/(η β φ) [d̄²/t0]
    double diffusion_time = 0;  // 4h²/(π² D) [t0]
};

class UndrainedFluid : public Coupling {
public:
    // A fluid for the layer `grains`/`wall`; continues from `restored` when that
    // holds a state, else starts at the scene's uniform p_initial.
    UndrainedFluid(const Scene& scene, const Grains& grains, const TopWall& wall, double box_length,
                   const FluidState& restored = FluidState{});

    void use_pool(ThreadPool*) override {}
    void push_at_once(Grains&, TopWall& wall, const Loads&, double) override { push_on_wall(wall); }
    // Every step (the update is a few operations: fluid.n_f does not apply).
    void apply(Grains& grains, TopWall& wall, const Loads& loads, double box_length, double dt,
               long step) override;
    void reset(const Grains& grains, const TopWall& wall, double p) override;
    const FluidState* saved_state() const override { return &state_; }
    // One pressure for the whole layer, top face included.
    FluidReadings read(const TopWall& wall, const Loads&) const override;

    double pressure() const { return state_.pressure[0]; }  // [E]
    // Darcy inflow through the bottom face in the last step, βφh̄(P_inj − P')/t_diff [d̄/t0]:
    // with it, βφh̄·(P' − P) + (h' − h) = flux·dt holds step by step (the fluid's volume balance).
    double bottom_flux() const { return bottom_flux_; }
    // The layer with its top wall where `wall` is now.
    LumpedLayer layer(const TopWall& wall) const;

private:
    void measure_solid(const Grains& grains);
    void push_on_wall(TopWall& wall) const { wall.fluid_fz = pressure() * box_length_; }

    FluidSpec spec_;
    const PermeabilityLaw* law_;
    double box_length_;
    // Of the layer as it was at the last reset or restore: the bottom wall
    // and the grains' sizes do not change during a run, so neither do these.
    double bottom_face_ = 0;   // z of the bottom wall's face [d̄]
    double solid_volume_ = 0;  // Σ π d³/6 of the interior grains [d̄³]
    double solid_area_ = 0;    // Σ π d²/4 [d̄²]
    // One node: pressure, porosities and the height they were taken at.
    FluidState state_;
    double bottom_flux_ = 0;
};

}  // namespace gouge
