// Reading, checking and writing the "fluid" section of a scene.
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/fluid/fluid_grid.h"
#include "core/fluid/permeability.h"
#include "core/scene/scene_reader.h"

namespace gouge {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
// Reference SI values of the fluid (SPEC §1): water.
constexpr double kBetaSi = 1.0e-9;  // 1/Pa
constexpr double kEtaSi = 1.0e-3;   // Pa·s

std::string number_text(double x) {
    std::ostringstream out;
    out.precision(6);
    out << x;
    return out.str();
}
}  // namespace

FluidSpec read_fluid_spec(SceneReader& reader, const Units& units, bool si, bool recorded) {
    FluidSpec f;
    // SI inputs: beta [1/Pa], eta [Pa·s], k_c [m²], pressures [Pa].
    const double beta_scale = si ? 1.0 / units.stress_pa() : 1.0;  // nondimensional → written
    const double eta_scale = si ? units.stress_pa() * units.time_s() : 1.0;
    const double k_scale = si ? units.length_m() * units.length_m() : 1.0;
    const double p_scale = si ? units.stress_pa() : 1.0;
    // Defaults: the reference SI fluid expressed in this scene's units.
    const double beta_default = kBetaSi * units.stress_pa();
    const double eta_default = kEtaSi / (units.stress_pa() * units.time_s());
    const double k_default = f.k_c;
    f.beta = reader.number("beta", beta_default * beta_scale, 0.0, kInf, true) / beta_scale;
    f.eta = reader.number("eta", eta_default * eta_scale, 0.0, kInf, true) / eta_scale;
    f.k_c = reader.number("k_c", k_default * k_scale, 0.0, kInf, true) / k_scale;
    std::set<std::string> laws;
    for (int k = 0; k < permeability_law_count(); ++k) laws.insert(permeability_law(k).name);
    f.permeability = reader.text("permeability", f.permeability, laws);
    f.spacing = reader.number("spacing", f.spacing, 0.5, 1000.0);
    f.solver = reader.text("solver", f.solver, {"implicit", "explicit"});
    f.n_f = static_cast<int>(reader.integer("n_f", f.n_f, 1, 1000000));
    // NaN: "not given", resolved to load.p_inj by finish_fluid_spec.
    f.p_initial = reader.has("p_initial") ? reader.number("p_initial", 0.0, 0.0, kInf) / p_scale
                                          : std::numeric_limits<double>::quiet_NaN();
    if (!reader.has("p_initial")) reader.accept("p_initial");
    f.allow_opening = reader.flag("allow_opening", f.allow_opening);
    f.model = reader.text("model", f.model, {"coupled", "drained", "undrained"});
    f.tolerance = reader.number("tolerance", f.tolerance, 1e-12, 0.1);
    // Each key's default: the passing form, or the central one's where the
    // scene names the central coupling or was recorded before the passing
    // form became the default (every scene written since names all three).
    const FluidSpec central = FluidSpec::central_form();
    f.coupling = reader.text("coupling", recorded ? central.coupling : f.coupling, {"central", "compact"});
    const FluidSpec& form = recorded || !f.compact() ? central : f;
    f.grid = reader.text("grid", form.grid, {"cells", "wall_rows"});
    f.grain_drag = reader.flag("grain_drag", form.grain_drag);
    f.grain_drag_law = form.grain_drag_law;
    if (f.grain_drag && !f.compact())
        throw SceneError("fluid.grain_drag", "true", "the grains' drag needs fluid.coupling \"compact\"");
    f.grain_drag_law = reader.text("grain_drag_law", f.grain_drag_law, {"mean_seepage", "single_grain"});
    f.grain_drag_factor = reader.number("grain_drag_factor", f.grain_drag_factor, 1e-3, 1e6);
    const char* off = "it shapes the grains' drag, which is off: set fluid.grain_drag true with it";
    if (!f.grain_drag && reader.has("grain_drag_law"))
        throw SceneError("fluid.grain_drag_law", "\"" + f.grain_drag_law + "\"", off);
    if (!f.grain_drag && reader.has("grain_drag_factor"))
        throw SceneError("fluid.grain_drag_factor", number_text(f.grain_drag_factor), off);
    if (f.coupling == "central" && f.grid != "wall_rows")
        throw SceneError("fluid.grid", "\"" + f.grid + "\"",
                         "the central coupling has nodes on the wall rows only: \"wall_rows\" (or "
                         "fluid.coupling \"compact\" for cells)");
    return f;
}

void finish_fluid_spec(Scene& s) {
    FluidSpec& f = *s.fluid;
    if (std::isnan(f.p_initial)) f.p_initial = s.load.p_inj;
    const double p_unit = s.written_in_si ? s.units.stress_pa() : 1.0;
    const std::string unit = s.written_in_si ? " Pa" : " E";
    if (!f.allow_opening) {
        if (s.load.p_inj >= s.load.sigma_n)
            throw SceneError("load.p_inj", number_text(s.load.p_inj * p_unit),
                             "P_inj at or above sigma_n = " + number_text(s.load.sigma_n * p_unit) +
                                 unit +
                                 " leaves no effective stress and opens the layer; set "
                                 "fluid.allow_opening = true to allow it");
        if (f.p_initial >= s.load.sigma_n)
            throw SceneError("fluid.p_initial", number_text(f.p_initial * p_unit),
                             "at or above sigma_n = " + number_text(s.load.sigma_n * p_unit) +
                                 unit + "; set fluid.allow_opening = true to allow it");
    }
    if (f.solver == "explicit" && f.model == "coupled") {
        // Worst case over the porosity clamp range and the smallest node spacing
        // the grid can have (round() to the node count shrinks it by up to 1/3).
        const PermeabilityLaw* law = find_permeability_law(f.permeability);
        const double diffusivity = max_k_over_phi(*law, f.k_c) / (f.eta * f.beta);
        const double l = s.box_length();
        const double h = l / s.grains.aspect;
        const FluidGrid g = FluidGrid::build(l, 0.0, h, f.spacing, f.layout());
        const double dx = g.dx(), dz = 0.9 * g.dz();  // 10% margin for compaction of the layer
        // A cell grid's first cell also drains through the half cell below it.
        double inv = (g.cells() ? 3.0 : 2.0) / (dz * dz);
        if (g.nx > 1) inv += 2.0 / (dx * dx);
        const double limit = 1.0 / (diffusivity * inv);
        const double dt_fluid = f.n_f * s.dt();
        if (dt_fluid > limit) {
            const double t_unit = s.written_in_si ? s.units.time_s() : 1.0;
            const std::string tu = s.written_in_si ? " s" : " t0";
            throw SceneError("fluid.solver", "\"explicit\"",
                             "the explicit fluid step n_f·dt = " + number_text(dt_fluid * t_unit) +
                                 tu + " exceeds its stability limit " +
                                 number_text(limit * t_unit) + tu + " (maximum diffusivity " +
                                 number_text(diffusivity) +
                                 " d̄²/t0 of this permeability); use solver \"implicit\", a smaller "
                                 "fluid.n_f or fluid.k_c");
        }
    }
}

nlohmann::json fluid_spec_to_json(const FluidSpec& f) {
    nlohmann::json j = {{"beta", f.beta},
                        {"eta", f.eta},
                        {"k_c", f.k_c},
                        {"permeability", f.permeability},
                        {"spacing", f.spacing},
                        {"solver", f.solver},
                        {"n_f", f.n_f},
                        {"p_initial", f.p_initial},
                        {"allow_opening", f.allow_opening}};
    // Written only when not the default, so that every scene from before the
    // choice existed keeps its text.
    if (f.model != "coupled") j["model"] = f.model;
    if (f.tolerance != 1e-5) j["tolerance"] = f.tolerance;
    // The coupling's form always: a recorded scene that names none of it is
    // from before the passing form became the default (read_fluid_spec).
    j["coupling"] = f.coupling;
    j["grid"] = f.grid;
    j["grain_drag"] = f.grain_drag;
    if (f.grain_drag) j["grain_drag_law"] = f.grain_drag_law;
    if (f.grain_drag_factor != 1.0) j["grain_drag_factor"] = f.grain_drag_factor;
    return j;
}

}  // namespace gouge
