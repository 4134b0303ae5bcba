#include "core/scene/scene_sections.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/grains/contact_law.h"
#include "core/parallel/thread_pool.h"

namespace gouge {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

double gamma_from_restitution(double e) {
    const double log_e = std::log(e);
    return 2.0 * (-log_e) / std::sqrt(M_PI * M_PI + log_e * log_e);
}

// Equal up to the round-off of converting dt or steps_per_collision to c_dt.
bool same_c_dt(double a, double b) { return std::abs(a - b) <= 1e-9 * std::abs(b); }

// The text of a refusal of a time knob given beside a preset.
std::string preset_conflict(const AccuracyPreset& p, const Scene& s, const std::string& key) {
    std::ostringstream out;
    out.precision(6);
    out << "given with \"accuracy\": \"" << p.name << "\", which sets the time step itself (c_dt " << p.c_dt
        << ", dt " << p.c_dt * std::sqrt(s.m_min() / s.contact.k_n) << " t0) and fluid.n_f " << p.n_f
        << ": remove " << key << " to run at the preset (the built-in scenes give a time step: `gouge-scene "
        << "--source NAME` prints one to edit), or remove \"accuracy\" to keep this value";
    return out.str();
}

std::string stability_limit_text(const Scene& s) {
    const double c_limit = s.c_dt_limit();
    return "the stability limit for this contact law is c_dt < " + std::to_string(c_limit) + " (dt < " +
           std::to_string(c_limit * std::sqrt(s.m_min())) + " t0)";
}
}  // namespace

void read_units(SceneReader& top, Scene& s) {
    auto units = top.section("units");
    const std::string system = units.text("system", "nondimensional", {"nondimensional", "SI"});
    s.written_in_si = system == "SI";
    s.units.d_mean_m = units.number("d_mean", s.units.d_mean_m, 0, kInf, true);
    s.units.E_pa = units.number("E", s.units.E_pa, 0, kInf, true);
    s.units.rho_s_kg_m3 = units.number("rho_s", s.units.rho_s_kg_m3, 0, kInf, true);
    units.finish();

}

void read_grains(SceneReader& top, Scene& s) {
    auto grains = top.section("grains");
    s.grains.d_std = grains.number("d_std", s.grains.d_std, 0.0, kInf);
    s.grains.d_min = grains.number("d_min", s.grains.d_min, 0.1, 1.0);
    s.grains.d_max = grains.number("d_max", s.grains.d_max, 1.0, 3.0);
    // The layer is sized either by its grain count and l/h, or by l and h
    // (lengths in d̄, or m in an SI scene): then the count is what fills l × h at
    // the dense area fraction, and the prepared thickness is measured, not imposed.
    const double length_scale = s.written_in_si ? s.units.d_mean_m : 1.0;
    const bool by_size = grains.has("length") || grains.has("height");
    if (by_size) {
        if (!grains.has("length") || !grains.has("height"))
            throw SceneError(grains.key_path(grains.has("length") ? "length" : "height"), "(alone)",
                             "give both grains.length and grains.height, or grains.interior and grains.aspect");
        if (grains.has("interior") || grains.has("aspect"))
            throw SceneError(grains.key_path(grains.has("interior") ? "interior" : "aspect"), "(with length/height)",
                             "give either interior and aspect, or length and height");
        const double l = grains.number("length", 0.0, 0.0, kInf, true) / length_scale;
        const double h = grains.number("height", 0.0, 0.0, kInf, true) / length_scale;
        s.grains.aspect = l / h;
        if (s.grains.aspect < 0.4 || s.grains.aspect > 4.0)
            throw SceneError(grains.key_path("length"), std::to_string(l) + " d̄ with height " + std::to_string(h) + " d̄",
                             "l/h must be from 0.4 to 4");
        s.grains.interior = std::max(2, static_cast<int>(std::lround(l * h * kDenseAreaFraction /
                                                                      (M_PI / 4.0 * s.mean_d_squared()))));
        grains.accept("interior");
        grains.accept("aspect");
    } else {
        s.grains.interior = static_cast<int>(grains.integer("interior", s.grains.interior, 2, 20000000));
        s.grains.aspect = grains.number("aspect", s.grains.aspect, 0.4, 4.0);
        grains.accept("length");
        grains.accept("height");
    }
    s.grains.seed = static_cast<std::uint64_t>(grains.integer("seed", 1, 0, 1L << 62));
    s.grains.layout = grains.text("layout", s.grains.layout, {"random", "lattice"});
    if (s.grains.lattice()) {
        // A resolved lattice scene names its law (0, 1, 1): that re-reads; another law is refused.
        const std::pair<const char*, double> law[] = {
            {"d_std", s.grains.d_std}, {"d_min", s.grains.d_min}, {"d_max", s.grains.d_max}};
        for (const auto& [key, value] : law)
            if (grains.has(key) && value != (std::string(key) == "d_std" ? 0.0 : 1.0))
                throw SceneError(grains.key_path(key), std::to_string(value),
                                 "a lattice is of equal discs of d̄: leave the diameter law out (or d_std 0, "
                                 "d_min = d_max = 1)");
        s.grains.d_std = 0.0;
        s.grains.d_min = s.grains.d_max = 1.0;
        const int columns = static_cast<int>(s.box_length());  // a lattice's box is its column count
        s.grains.interior = columns * std::max(2, static_cast<int>(std::lround(double(s.grains.interior) / columns)));
    }
    if (s.grains.d_min == s.grains.d_max && s.grains.d_min != 1.0)
        throw SceneError("grains.d_min", std::to_string(s.grains.d_min),
                         "d_min = d_max is only allowed for monodisperse grains of diameter 1");
    grains.finish();

}

void read_contact(SceneReader& top, Scene& s) {
    auto contact = top.section("contact");
    s.contact.kt_over_kn = contact.number("kt_over_kn", s.contact.kt_over_kn, 0.0, 10.0);
    s.contact.mu_g = contact.number("mu_g", s.contact.mu_g, 0.0, 10.0);
    if (contact.has("restitution") && contact.has("gamma_n"))
        throw SceneError("contact.restitution", "(given with gamma_n)",
                         "give either restitution or gamma_n, not both");
    s.contact.gamma_n = contact.number("gamma_n", s.contact.gamma_n, 0.0, 1.4);
    if (contact.has("restitution"))
        s.contact.gamma_n = gamma_from_restitution(contact.number("restitution", 1.0, 0.0, 1.0, true));
    else
        contact.accept("restitution");
    contact.finish();

}

void read_integration(SceneReader& top, const nlohmann::json& root, bool recorded, const AccuracyPreset*& preset,
                      Scene& s) {
    auto integration = top.section("integration");
    s.integration.skin = integration.number("skin", s.integration.skin, 0.0, 2.0, true);
    if (integration.has("c_dt") + integration.has("dt") + integration.has("steps_per_collision") > 1)
        throw SceneError(integration.has("dt") ? "integration.dt" : "integration.steps_per_collision",
                         "(given with another)", "give one of c_dt, dt and steps_per_collision, not both");
    const double time_scale = s.written_in_si ? s.units.time_s() : 1.0;
    const double c_limit = s.c_dt_limit();
    const std::string limit_text = stability_limit_text(s);
    s.integration.c_dt = integration.number("c_dt", s.integration.c_dt, 0.0, kInf, true);
    if (integration.has("dt")) {
        const double dt = integration.number("dt", 0.0, 0.0, kInf, true) / time_scale;
        s.integration.c_dt = dt / std::sqrt(s.m_min() / s.contact.k_n);
        if (s.integration.c_dt >= c_limit)
            throw SceneError("integration.dt", SceneReader::describe(root["integration"]["dt"]),
                             "at or above " + limit_text);
    } else {
        integration.accept("dt");
    }
    if (integration.has("steps_per_collision")) {
        // The rule of thumb of DEM codes ("dt = t_c/50"): t_c of the two
        // smallest grains, the shortest collision in the layer.
        const double t_c = binary_contact_time(s.contact.k_n, s.contact.gamma_n, 0.5 * s.m_min());
        const double n = integration.number("steps_per_collision", 0.0, 1.0, kInf);
        s.integration.c_dt = t_c / n / std::sqrt(s.m_min() / s.contact.k_n);
        if (s.integration.c_dt >= c_limit)
            throw SceneError("integration.steps_per_collision",
                             SceneReader::describe(root["integration"]["steps_per_collision"]),
                             "more than " + std::to_string(t_c / (c_limit * std::sqrt(s.m_min() / s.contact.k_n))) +
                                 " steps per collision of the smallest grains (t_c = " + std::to_string(t_c) +
                                 " t0): fewer is at or above " + limit_text);
    } else {
        integration.accept("steps_per_collision");
    }
    // A preset is a fourth way of giving the step, and c_dt, dt and
    // steps_per_collision already exclude one another: the same step given
    // twice is no conflict (a written scene reads back), another one is.
    const char* step_key = integration.has("c_dt")   ? "c_dt"
                           : integration.has("dt") ? "dt"
                           : integration.has("steps_per_collision") ? "steps_per_collision"
                                                                    : nullptr;
    if (preset && step_key) {
        if (same_c_dt(s.integration.c_dt, preset->c_dt)) {
            s.integration.c_dt = preset->c_dt;
        } else if (recorded) {
            preset = nullptr;  // what ran is the recorded step, not the name
            s.accuracy.clear();
        } else {
            throw SceneError(integration.key_path(step_key), SceneReader::describe(root["integration"][step_key]),
                             preset_conflict(*preset, s, integration.key_path(step_key)));
        }
    }
    if (s.integration.c_dt >= c_limit && preset && !integration.has("c_dt"))
        throw SceneError("accuracy", s.accuracy,
                         "a preset whose c_dt = " + std::to_string(preset->c_dt) + " is at or above " + limit_text +
                             "; give integration.c_dt or another preset");
    if (s.integration.c_dt >= c_limit)
        throw SceneError("integration.c_dt", std::to_string(s.integration.c_dt), "at or above " + limit_text);
    s.integration.threads =
        static_cast<int>(integration.integer("threads", 0, 1, ThreadPool::kMaxThreads));
    integration.finish();

}

void read_load(SceneReader& top, const nlohmann::json& root, Scene& s) {
    // Stresses are written in Pa in an SI scene, in units of E otherwise.
    const double stress_scale = s.written_in_si ? s.units.E_pa : 1.0;
    auto load = top.section("load");
    try {
        s.load.sigma_n = load.number("sigma_n", s.load.sigma_n * stress_scale, 0.0, 0.1 * stress_scale, true) /
                         stress_scale;
    } catch (const SceneError& e) {
        // 1e7 meant as Pa is the usual mistake: say how the number was read.
        const nlohmann::json& given = root["load"]["sigma_n"];
        if (s.written_in_si || !given.is_number() || !(given.get<double>() > 0.1)) throw;
        const std::string what = e.what();
        const std::string allowed = what.substr(what.find(": ", what.find("' = ")) + 2);
        throw SceneError(e.key(), SceneReader::describe(given),
                         allowed + " [read in units of E because the scene has no \"units\" "
                                   "section; for Pa write \"units\": {\"system\": \"SI\", ...}]");
    }
    if (load.has("tau") && load.has("tau_over_sigma_n"))
        throw SceneError("load.tau", "(given with tau_over_sigma_n)", "give either tau or tau_over_sigma_n");
    s.load.tau = 0.2 * s.load.sigma_n;
    if (load.has("tau"))
        s.load.tau = load.number("tau", 0.0, -s.load.sigma_n * stress_scale, s.load.sigma_n * stress_scale) /
                     stress_scale;
    else
        load.accept("tau");
    s.load.tau = load.number("tau_over_sigma_n", s.load.tau / s.load.sigma_n, -1.0, 1.0) * s.load.sigma_n;
    // Up to 10·sigma_n: P_inj >= sigma_n needs fluid.allow_opening (finish_fluid_spec).
    s.load.p_inj = load.number("p_inj", 0.0, 0.0, 10.0 * s.load.sigma_n * stress_scale) / stress_scale;
    load.finish();

}

void read_preparation(SceneReader& top, Scene& s) {
    const double c_limit = s.c_dt_limit();
    const std::string limit_text = stability_limit_text(s);
    auto prep = top.section("preparation");
    s.preparation.c_dt = prep.number("c_dt", std::min(0.1, 0.5 * c_limit), 0.0, kInf, true);
    if (s.preparation.c_dt >= c_limit)
        throw SceneError("preparation.c_dt", std::to_string(s.preparation.c_dt), "at or above " + limit_text);
    s.preparation.damping = prep.number("damping", s.preparation.damping, 0.0, 10.0);
    s.preparation.ke_per_grain = prep.number("ke_per_grain", s.preparation.ke_per_grain, 0.0, kInf, true);
    s.preparation.max_steps = prep.integer("max_steps", s.preparation.max_steps, 1, 1L << 40);
    prep.finish();

}

void read_fluid(SceneReader& top, const nlohmann::json& root, bool recorded, const AccuracyPreset*& preset,
                Scene& s) {
    if (top.has("fluid")) {
        auto fluid = top.section("fluid");
        s.fluid = read_fluid_spec(fluid, s.units, s.written_in_si, recorded);
        if (preset && !fluid.has("n_f")) {
            s.fluid->n_f = preset->n_f;
        } else if (preset && s.fluid->n_f != preset->n_f) {
            if (!recorded)
                throw SceneError("fluid.n_f", SceneReader::describe(root["fluid"]["n_f"]),
                                 preset_conflict(*preset, s, "fluid.n_f"));
            preset = nullptr;
            s.accuracy.clear();
        }
        fluid.finish();
    } else {
        top.accept("fluid");
    }
}

}  // namespace gouge
