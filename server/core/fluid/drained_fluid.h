#pragma once
// The drained limit of the pore fluid: diffusion so fast against the grains'
// motion that the pore pressure is P_inj everywhere at every step. A uniform
// pressure has no gradient, so no grain feels it; the top wall's face carries
// P_inj·l against sigma_n·l, and the contacts carry sigma_n − P_inj. No grid,
// no state of its own: the cost of a dry step. The coupled model
// (pore_fluid.h) tends to this one as t_diff/ζ_v → 0 (docs/fluid.md).
#include "core/fluid/coupling.h"

namespace gouge {

class DrainedFluid : public Coupling {
public:
    void use_pool(ThreadPool*) override {}
    void push_at_once(Grains&, TopWall& wall, const Loads& loads, double box_length) override {
        push_on_wall(wall, loads, box_length);
    }
    void apply(Grains&, TopWall& wall, const Loads& loads, double box_length, double, long) override {
        push_on_wall(wall, loads, box_length);
    }
    // P = P_inj throughout: the excess pressure at the top face and on average
    // is P_inj; no flux is modelled, diffusion is instant, no depth profile.
    FluidReadings read(const TopWall&, const Loads& loads) const override {
        FluidReadings r;
        r.mean_pressure = r.top_pressure = loads.p_inj;
        return r;
    }

private:
    // The fluid's force on the top wall: P_inj at its face × l × d̄ of depth.
    static void push_on_wall(TopWall& wall, const Loads& loads, double box_length) {
        wall.fluid_fz = loads.p_inj * box_length;
    }
};

}  // namespace gouge
