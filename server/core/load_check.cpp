#include "core/load_check.h"

#include <cmath>
#include <sstream>

#include "core/fluid/coupling.h"
#include "core/world.h"

namespace gouge {

namespace {
std::string text(double x) {
    std::ostringstream out;
    out.precision(6);
    out << x;
    return out.str();
}
}  // namespace

std::optional<LoadRefusal> refuse_loads(const Scene& scene, const Loads& loads, bool opening_confirmed,
                                        double unit, const std::string& unit_name) {
    const std::string u = " " + unit_name;
    const double s = loads.sigma_n, p = loads.p_inj;
    auto in_unit = [&](double x) { return text(x * unit); };
    if (!std::isfinite(s) || !(s > 0.0) || s > 0.1)
        return LoadRefusal{"sigma_n", s, "0 < sigma_n ≤ " + in_unit(0.1) + u};
    if (!std::isfinite(loads.tau) || std::abs(loads.tau) > s)
        return LoadRefusal{"tau", loads.tau,
                           "|tau| ≤ sigma_n (tau " + in_unit(loads.tau) + ", sigma_n " + in_unit(s) + u + ")"};
    if (!scene.fluid) {
        if (p != 0.0) return LoadRefusal{"p_inj", p, "0: this scene is dry (no pore fluid)"};
        return std::nullopt;
    }
    // One statement of the range for every refusal of p_inj, so a caller never
    // reads two different upper limits: below sigma_n for a scene that keeps
    // the layer closed, up to 10·sigma_n (with the request's confirmation at
    // or above sigma_n) for one that sets fluid.allow_opening.
    const bool may_open = scene.fluid->allow_opening;
    const std::string range =
        may_open ? "0 ≤ p_inj ≤ 10·sigma_n = " + in_unit(10.0 * s) + u +
                       " (p_inj " + in_unit(p) + u + "; at or above sigma_n = " + in_unit(s) + u +
                       " only with the request's confirmation, as the scene sets fluid.allow_opening)"
                 : "0 ≤ p_inj < sigma_n = " + in_unit(s) + u + " (p_inj " + in_unit(p) + u +
                       "; at or above sigma_n no effective stress is left and the layer opens, "
                       "allowed only if the scene sets fluid.allow_opening)";
    if (!std::isfinite(p) || p < 0.0 || p > 10.0 * s) return LoadRefusal{"p_inj", p, range};
    if (p >= s && !(may_open && opening_confirmed)) return LoadRefusal{"p_inj", p, range, true};
    return std::nullopt;
}

std::optional<std::string> check_loads(const Scene& scene, const Loads& loads) {
    const bool si = scene.written_in_si;
    const double unit = si ? scene.units.stress_pa() : 1.0;
    const std::string u = si ? "Pa" : "E";
    const auto r = refuse_loads(scene, loads, true, unit, u);
    if (!r) return std::nullopt;
    // A scene without a units section is read in E: a stress written in Pa is
    // then a million times too large, so say how the number was read.
    const std::string read_as =
        si ? "" : " (read in units of E because the scene has no \"units\" section; "
                  "for Pa write \"units\": {\"system\": \"SI\", ...})";
    return "'load." + r->load + "' = " + text(r->value * unit) + " " + u + read_as + ": allowed " +
           r->allowed;
}

std::optional<std::string> check_fluid_step(const World& world) {
    const Coupling* fluid = world.coupling();
    const std::optional<double> explicit_limit = fluid ? fluid->explicit_step_limit() : std::nullopt;
    if (!explicit_limit) return std::nullopt;
    const Scene& scene = world.scene();
    const double step = scene.fluid->n_f * world.dt();
    const double limit = *explicit_limit;
    if (step <= limit) return std::nullopt;
    const double unit = scene.written_in_si ? scene.units.time_s() : 1.0;
    const std::string u = scene.written_in_si ? " s" : " t0";
    return "fluid 'solver' = \"explicit\": the fluid step n_f·dt = " + text(step * unit) + u +
           " exceeds the stability limit " + text(limit * unit) + u +
           " of the current state; allowed n_f·dt ≤ the limit (use the implicit solver)";
}

}  // namespace gouge
