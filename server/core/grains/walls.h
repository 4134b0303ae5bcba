#pragma once
// The two walls (SPEC §3). The bottom wall row is fixed. The top wall row is
// one rigid body, free in x and z, not rotating, whose mass is its grains'; it
// carries the applied loads sigma_n and tau as forces stress × l × d̄.
#include <vector>

#include "core/fields.h"

namespace gouge {

struct Loads {
    double sigma_n = 1e-3;  // normal stress on the top wall [E], pushes it down
    double tau = 0.2e-3;    // shear stress on the top wall [E], along +x
    double p_inj = 0.0;     // reservoir excess pore pressure at the bottom wall [E]
};

struct TopWall : Fields<TopWall> {
    double x = 0.0, z = 0.0;     // body position (x unwrapped: it accumulates slip)
    double vx = 0.0, vz = 0.0;   // body velocity [d̄/t0]
    double mass = 0.0;           // sum of its grains' masses [m̄]
    double fx = 0.0, fz = 0.0;   // total force on the body this step (contacts + loads + fluid)
    double contact_fx = 0.0, contact_fz = 0.0;  // part of it from grain contacts
    double fluid_fz = 0.0;       // pore pressure pushing the wall up (set by the fluid coupling)
    bool held = false;           // when true the wall does not move (tests, preparation)
    std::vector<double> grain_dx, grain_dz;     // offsets of its grains from (x, z)

    // Every stored column by name (core/fields.h).
    template <class Self, class Visitor>
    static void visit_fields(Self& self, Visitor& visit) {
        visit("grain_dx", self.grain_dx);
        visit("grain_dz", self.grain_dz);
    }
};

}  // namespace gouge
