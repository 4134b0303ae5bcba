#include "core/load_check.h"

#include <cmath>
#include <sstream>

#include "core/pore_fluid.h"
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

std::optional<std::string> check_loads(const Scene& scene, const Loads& loads) {
    const double unit = scene.written_in_si ? scene.units.stress_pa() : 1.0;
    const std::string u = scene.written_in_si ? " Pa" : " E";
    auto refuse = [&](const char* field, double value, const std::string& allowed) {
        return std::string("'") + field + "' = " + text(value * unit) + u + ": " + allowed;
    };
    const double s = loads.sigma_n;
    if (!std::isfinite(s) || !(s > 0.0) || s > 0.1)
        return refuse("load.sigma_n", s, "allowed (0, " + text(0.1 * unit) + "]" + u);
    if (!std::isfinite(loads.tau) || std::abs(loads.tau) > s)
        return refuse(
            "load.tau", loads.tau,
            "allowed [-sigma_n, sigma_n] = [" + text(-s * unit) + ", " + text(s * unit) + "]" + u);
    const double p = loads.p_inj;
    if (!scene.fluid) {
        if (p != 0.0)
            return refuse("load.p_inj", p, "allowed 0 (a dry scene has no pore pressure)");
        return std::nullopt;
    }
    if (!std::isfinite(p) || p < 0.0 || p > 10.0 * s)
        return refuse("load.p_inj", p,
                      "allowed [0, 10·sigma_n] = [0, " + text(10.0 * s * unit) + "]" + u);
    if (p >= s && !scene.fluid->allow_opening)
        return refuse("load.p_inj", p,
                      "at or above sigma_n = " + text(s * unit) + u +
                          " leaves no effective stress and opens the layer; allowed [0, sigma_n) "
                          "unless the scene sets fluid.allow_opening = true");
    return std::nullopt;
}

std::optional<std::string> check_fluid_step(const World& world) {
    const PoreFluid* fluid = world.pore_fluid();
    if (!fluid || world.scene().fluid->solver != "explicit") return std::nullopt;
    const double step = fluid->spec().n_f * world.dt();
    const double limit = fluid->explicit_limit();
    if (step <= limit) return std::nullopt;
    const Scene& scene = world.scene();
    const double unit = scene.written_in_si ? scene.units.time_s() : 1.0;
    const std::string u = scene.written_in_si ? " s" : " t0";
    return "fluid 'solver' = \"explicit\": the fluid step n_f·dt = " + text(step * unit) + u +
           " exceeds the stability limit " + text(limit * unit) + u +
           " of the current state; allowed n_f·dt ≤ the limit (use the implicit solver)";
}

}  // namespace gouge
