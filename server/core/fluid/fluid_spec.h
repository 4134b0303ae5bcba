#pragma once
// Pore-fluid parameters of a wet scene (SPEC §4). A dry scene has none.
// Values are nondimensional inside the core (units.h; docs/fluid.md has the
// scales). The defaults are the reference SI values (beta = 1e-9 1/Pa,
// eta = 1e-3 Pa·s) in the default units (d̄ = 0.01 m, E = 1e10 Pa,
// rho_s = 2640 kg/m³); read_fluid_spec converts them with the scene's units.
#include <string>

#include "core/fluid/grid_layout.h"

namespace gouge {

struct FluidSpec {
    double beta = 1.0e1;     // fluid compressibility [1/E]: 1e-9 1/Pa · 1e10 Pa
    double eta = 2.6896e-8;  // fluid viscosity [E·t0]: 1e-3 Pa·s / (1e10 Pa · 3.718e-6 s)
    double k_c = 3.0e-6;     // permeability prefactor [d̄²] (3e-10 m²; docs/fluid.md)
    std::string permeability = "carman_kozeny";  // a name of permeability.h's table
    double spacing = 2.0;                        // grid spacing Delta [d̄]
    std::string solver = "implicit";             // "implicit" or "explicit"
    int n_f = 1;                                 // fluid step every n_f DEM steps
    double p_initial = 0.0;      // initial uniform excess pressure [E] (scene default: load.p_inj)
    bool allow_opening = false;  // accept P_inj ≥ sigma_n (the layer may open)
    // "coupled": the pore-pressure field on its grid (pore_fluid.h). "drained":
    // the limit of fast diffusion, P = P_inj everywhere at every step, so the
    // grains feel no gradient and the top wall carries sigma_n − P_inj; no grid,
    // the cost of a dry step (drained_fluid.h). "undrained": the limit of slow
    // diffusion, one pressure for the layer answering its dilation and leaking
    // to the reservoir over t_diff; no grid either (undrained_fluid.h).
    std::string model = "coupled";
    bool drained() const { return model == "drained"; }
    bool undrained() const { return model == "undrained"; }
    // Matrix-free implicit solves stop when their error bound is this fraction
    // of the step's pressure increment (docs/fluid.md, "Tolerance").
    double tolerance = 1e-5;
    // The grain–fluid coupling's form. The default is the form that passes
    // the consolidation test (docs/accuracy.md): "compact" on 2 d̄ "cells"
    // with the grains' "single_grain" drag. A scene that names "central"
    // gets that coupling's own defaults (wall rows, no drag): the form of
    // every wet result documented before this default, still selectable to
    // compare with them. A scene recorded before this default (a checkpoint,
    // a run file) names none of these keys and reads as it was written:
    // central_form() below; read_fluid_spec applies it.
    //
    // "central": node velocities, central differences. "compact": on the
    // faces between nodes, no odd-even mode (compact_coupling.h, docs/fluid.md).
    std::string coupling = "compact";
    bool compact() const { return coupling == "compact"; }
    // Where the nodes lie (fluid_grid.h): "cells" (cell centres, the
    // reservoir meeting the layer at the wall face, a deposit as wide as a
    // grain's neighbourhood; the compact coupling only: docs/fluid.md, "Where
    // the reservoir meets the layer") or "wall_rows" (rows on the wall faces,
    // the bottom one held at P_inj).
    std::string grid = "cells";
    GridLayout layout() const { return grid == "cells" ? GridLayout::cells : GridLayout::wall_rows; }
    // Darcy's drag on each grain's motion relative to the solid around it,
    // with its reaction on that solid (compact_drag.h); off in the reference
    // study's model; the compact coupling only. It reads each step's
    // velocities, so it is taken at every step whatever n_f.
    bool grain_drag = true;
    // The drag coefficient per grain volume (docs/fluid.md, "Grains that move
    // through the fluid"): "single_grain", η/k, a disc moving through a Darcy
    // medium of permeability k that stands still (a grain among others that
    // stand still is such a disc: the law of the form that passes the
    // consolidation test); "mean_seepage", η·φ²/(k·(1 − φ)), the exchange of
    // a uniform flow through the whole solid.
    // grain_drag_factor multiplies either: a sensitivity knob for measuring
    // how the answer depends on the drag, not a calibrated parameter.
    std::string grain_drag_law = "single_grain";
    double grain_drag_factor = 1.0;

    // The form of the central coupling, and of every scene recorded before
    // the passing form became the default: wall rows, no drag.
    static FluidSpec central_form() {
        FluidSpec f;
        f.coupling = "central", f.grid = "wall_rows", f.grain_drag = false;
        f.grain_drag_law = "mean_seepage";
        return f;
    }
};

}  // namespace gouge
