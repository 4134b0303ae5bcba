#pragma once
// Which fluid model suits a layer: the ratio of its diffusion time to its
// momentum time. Far below one the pore pressure keeps up with the grains and
// the drained model (no grid, a dry step's cost) gives what the coupled one
// does; near one the pressure lags the grains — dilatancy hardening, the
// failure delay of docs/results.md — and only the coupled model shows it; far
// above one the fluid barely moves while the grains slip, and the undrained
// model's one pressure for the layer may do.
#include <string>

#include "core/world.h"

namespace gouge {

// The rate-strengthening coefficient assumed for the momentum time before a
// loop has measured it: branch-3 lambda of the 600-grain ensembles is 39–52 t0
// (docs/results.md).
constexpr double kAssumedLambda = 45.0;  // [t0]
// Above this t_diff/zeta_v the drained model is a poor choice: at 7e-3
// (k_c = 1e-6 d̄², setup B) the coupled failure delay is already 1.8 times the
// one at 1e-4 (docs/results.md, "The delay against permeability").
constexpr double kDrainedRatioLimit = 1e-3;
// Below this t_diff/zeta_v the undrained model is a poor choice: its one
// pressure for the layer stands for a field that must be nearly uniform
// while the grains move. Measured (docs/fluid.md, 4 packings, a shear step
// on default-wet): at a ratio of 9.6 the undrained layer dilates 35 % less
// than the coupled one and arrests where it creeps; at 96 its dilation and
// porosity agree within their errors.
constexpr double kUndrainedRatioLimit = 100.0;
// Above this t_diff/zeta_v a coupled form that fails the consolidation test
// lets the pressure reach the layer faster than flow brings it, and Info
// says so (docs/accuracy.md, "The consolidation test, at rest"): at 0.4
// (k_c = 3e-8 d̄², a layer at rest) the top pressure of a ramped P_inj step
// missed the consolidation curve by 0.50–1.7 of the step with the central
// coupling on 2 d̄ wall rows, by 0.37–0.72 with the compact one on 2 d̄ cells
// without the grains' drag and by 0.17–0.33 on 1 d̄ cells (8 packings each);
// at 0.012 (k_c = 1e-6 d̄²) the step rose slower than the rigid series, as
// consolidation wants. The limit lies between; 0.1 is not measured closer.
// The compact coupling on 2 d̄ cells with the grains' single-grain drag
// passes the test and gets no warning; the note names it to every form
// that fails.
constexpr double kCouplingRatioLimit = 0.1;

struct FluidModelChoice {
    std::string model;         // the model in force ("" for a dry scene)
    double diffusion_time = 0; // t_diff = 4h²/(pi²·D) of the layer now [t0]
    // zeta_v = 4·rho_s·nu·h²/(pi²·sigma'·lambda), nu = 1 − phi2, lambda assumed:
    // 8330 t0 on default-wet; setup B's failure transients measured 10500 ± 1400
    // at k_c 1e-4, the formula with the dry λ 39.1 gives 10200 (docs/fluid.md) [t0]
    double momentum_time = 0;
    double ratio = 0;          // t_diff / zeta_v
    bool poor = false;         // the model in force is a poor choice at this ratio
    // The coupled model at a ratio where the pressure runs ahead of flow
    // (the note says by how much on the form in force, and the best form).
    bool coupling_poor = false;
    std::string note;          // one line saying which model applies, for Info and the log
};

// For a wet world (a dry one gets an empty model and note).
FluidModelChoice assess_fluid_model(const World& world);

}  // namespace gouge
