#pragma once
// The evolving part of the pore fluid, exported and restored bit for bit with
// the rest of a WorldState. Empty vectors mean "no fluid state" (a dry world,
// or a packing prepared dry): a wet world then starts from its scene's initial
// pressure.
#include <string>
#include <vector>

namespace gouge {

struct FluidState {
    std::vector<double> pressure;  // excess pore pressure at the grid nodes [E], row-major (z rows)
    std::vector<double> porosity;  // mapped 3D porosity at the nodes, from the last fluid step
    std::vector<double> porosity_2d;  // 2D porosity at the nodes, from the last fluid step
    int nx = 0, nz = 0;               // grid shape the vectors belong to
    double height = 0;                // grid height at the last fluid step [d̄] (rows stretch)
    // The pressure-gradient force on each interior grain from the last fluid
    // step, indexed by grain id (ids survive the re-sorting of the grains), held
    // until the next fluid step [m̄·d̄/t0²]. Empty: computed afresh at the next step.
    std::vector<double> grain_fx, grain_fz;

    bool empty() const { return pressure.empty(); }
    // Fields that files written before they existed lack (the held forces:
    // without them the next step computes the forces afresh).
    static bool optional_field(const std::string& name) { return name == "grain_fx" || name == "grain_fz"; }

    // Every stored column by name: hashing, checkpoints and file I/O walk this list.
    template <class Visitor>
    void for_each_field(Visitor&& visit) {
        visit_fields(*this, visit);
    }
    template <class Visitor>
    void for_each_field(Visitor&& visit) const {
        visit_fields(*this, visit);
    }
    template <class Self, class Visitor>
    static void visit_fields(Self& self, Visitor& visit) {
        visit("pressure", self.pressure);
        visit("porosity", self.porosity);
        visit("porosity_2d", self.porosity_2d);
        visit("grain_fx", self.grain_fx);
        visit("grain_fz", self.grain_fz);
    }
};

}  // namespace gouge
