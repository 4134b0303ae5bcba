#include "core/scene/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/scene/accuracy_preset.h"
#include "core/scene/scene_reader.h"
#include "core/scene/scene_sections.h"

namespace gouge {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// <d²> of the truncated Gaussian diameter law, by Simpson's rule.
double mean_d_squared(const GrainSpec& g) {
    if (g.d_max - g.d_min < 1e-12) return g.d_min * g.d_min;
    const int n = 400;
    const double h = (g.d_max - g.d_min) / n;
    double weight_sum = 0.0, moment_sum = 0.0;
    for (int k = 0; k <= n; ++k) {
        const double d = g.d_min + k * h;
        const double z = g.d_std > 0 ? (d - 1.0) / g.d_std : 0.0;
        const double w = std::exp(-0.5 * z * z) * ((k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2));
        weight_sum += w;
        moment_sum += w * d * d;
    }
    return moment_sum / weight_sum;
}

void check_box(const Scene& s) {
    const double l = s.box_length();
    const double h = l / s.grains.aspect;
    const double cell = s.grains.d_max + s.integration.skin;
    if (h < 2.0 * s.grains.d_max)
        throw SceneError("grains.interior", std::to_string(s.grains.interior),
                         "too few grains for aspect " + std::to_string(s.grains.aspect) +
                             ": the layer would be " + std::to_string(h) +
                             " d̄ thick, less than two grain rows (" +
                             std::to_string(2.0 * s.grains.d_max) + " d̄)");
    if (l < 3.0 * cell)
        throw SceneError("grains.interior", std::to_string(s.grains.interior),
                         "too few grains for aspect " + std::to_string(s.grains.aspect) +
                             ": the periodic length " + std::to_string(l) +
                             " d̄ must hold at least 3 neighbour cells of " + std::to_string(cell) +
                             " d̄");
}
}  // namespace

double Scene::m_min() const { return grains.d_min * grains.d_min * grains.d_min; }

double Scene::dt() const { return integration.c_dt * std::sqrt(m_min() / contact.k_n); }

double Scene::c_dt_limit() const {
    // The fastest mode of a packing, not of a pair: in a chain of the smallest
    // grains, neighbours moving in antiphase each feel two springs, w0² = 4·k_n/m_min
    // (twice the pair's 2·k_n/m_min), with damping ratio zeta = gamma_n/sqrt(2).
    // Velocity Verlet on a damped oscillator is stable for dt < (2/w0)(sqrt(1+z²) − z).
    // The tangential spring with free rotation oscillates at 3.5·k_t/m_ij for a pair
    // (solid spheres, I = m d²/10), twice that in the chain: dt < 2/w_t. The pair
    // limits let packings at 0.72–0.99 of them heat up or blow up (docs/extremes.md);
    // these are 1/sqrt(2) of them at gamma_n = 0. In units of sqrt(m_min/k_n):
    const double zeta = contact.gamma_n / std::sqrt(2.0);
    const double normal = std::sqrt(1.0 + zeta * zeta) - zeta;
    const double tangential =
        contact.kt_over_kn > 0 ? std::sqrt(2.0) / std::sqrt(7.0 * contact.kt_over_kn) : kInf;
    return std::min(normal, tangential);
}

double Scene::mean_d_squared() const { return gouge::mean_d_squared(grains); }

namespace {
// Columns of a hexagonal lattice of `interior` discs at l/h = aspect: c·r = N
// and c/(r·√3/2) = aspect.
int lattice_columns(const GrainSpec& g) {
    return std::max(3, static_cast<int>(std::lround(std::sqrt(g.interior * g.aspect * std::sqrt(3.0) / 2.0))));
}
}  // namespace

double Scene::box_length() const {
    if (grains.lattice()) return lattice_columns(grains);  // discs of d̄ side by side
    const double grain_area = grains.interior * M_PI / 4.0 * mean_d_squared();
    return std::sqrt(grain_area / kDenseAreaFraction * grains.aspect);
}

int Scene::wall_grains_per_row() const {
    return std::max(1, static_cast<int>(std::lround(box_length())));
}

namespace {

Scene parse_scene_text(const std::string& json_text, bool recorded) {
    nlohmann::json root;
    // The JSON reader refuses a number too large for a double (1e999) instead
    // of reading it as inf; track the key path so that the error can name it.
    std::vector<std::string> path;
    auto track = [&path](int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
        if (event == nlohmann::json::parse_event_t::key) {
            path.resize(static_cast<std::size_t>(std::max(depth, 1)));
            path.back() = parsed.get<std::string>();
        }
        return true;
    };
    try {
        root = nlohmann::json::parse(json_text, track);
    } catch (const nlohmann::json::out_of_range& e) {
        std::string key;
        for (const auto& part : path) key += (key.empty() ? "" : ".") + part;
        const std::string what = e.what();
        const auto open = what.find('\''), close = what.rfind('\'');
        const std::string value = open < close ? what.substr(open + 1, close - open - 1) : "(number)";
        throw SceneError(key.empty() ? "<scene>" : key, value,
                         "expected a finite number (this one overflows a double)");
    } catch (const nlohmann::json::parse_error& e) {
        throw SceneError("<scene>", "(text)", std::string("not valid JSON: ") + e.what());
    }
    Scene s;
    SceneReader top(root, "");
    s.name = top.free_text("name", s.name);
    // A preset sets the time knobs (c_dt and n_f); a scene that gives another
    // value of either is refused below (docs/decisions.md, "A preset or the
    // scene's time step, never both").
    std::set<std::string> preset_names;
    for (const AccuracyPreset& p : accuracy_presets()) preset_names.insert(p.name);
    s.accuracy = top.text("accuracy", "", preset_names);
    const AccuracyPreset* preset = find_accuracy_preset(s.accuracy);
    if (preset) s.integration.c_dt = preset->c_dt;

    read_units(top, s);
    read_grains(top, s);
    read_contact(top, s);
    read_integration(top, root, recorded, preset, s);
    read_load(top, root, s);
    read_preparation(top, s);
    read_fluid(top, root, recorded, preset, s);
    if (s.load.p_inj != 0.0 && !s.fluid)
        throw SceneError("load.p_inj", std::to_string(s.load.p_inj * (s.written_in_si ? s.units.E_pa : 1.0)),
                         "a dry scene (no 'fluid' section) has no pore pressure; use 0");
    top.finish();
    check_box(s);
    if (s.fluid) finish_fluid_spec(s);
    return s;
}
}  // namespace

Scene parse_scene(const std::string& json_text) { return parse_scene_text(json_text, false); }
Scene parse_recorded_scene(const std::string& json_text) { return parse_scene_text(json_text, true); }

std::string scene_to_json(const Scene& s) {
    nlohmann::json j;
    j["name"] = s.name;
    j["units"] = {{"system", "nondimensional"},
                  {"d_mean", s.units.d_mean_m},
                  {"E", s.units.E_pa},
                  {"rho_s", s.units.rho_s_kg_m3}};
    j["grains"] = {{"interior", s.grains.interior}, {"aspect", s.grains.aspect},
                   {"d_std", s.grains.d_std},       {"d_min", s.grains.d_min},
                   {"d_max", s.grains.d_max},       {"seed", s.grains.seed}};
    if (s.grains.lattice()) j["grains"]["layout"] = s.grains.layout;
    j["contact"] = {{"kt_over_kn", s.contact.kt_over_kn},
                    {"gamma_n", s.contact.gamma_n},
                    {"mu_g", s.contact.mu_g}};
    // integration.threads is not written: it is how a run is executed, not what
    // it computes (any count gives the same bits), so checkpoints, packings and
    // run files stay readable by builds that predate it and a restored run
    // takes its thread count from its own command line.
    j["integration"] = {{"c_dt", s.integration.c_dt}, {"skin", s.integration.skin}};
    j["load"] = {{"sigma_n", s.load.sigma_n}, {"tau", s.load.tau}, {"p_inj", s.load.p_inj}};
    j["preparation"] = {{"c_dt", s.preparation.c_dt},
                        {"damping", s.preparation.damping},
                        {"ke_per_grain", s.preparation.ke_per_grain},
                        {"max_steps", s.preparation.max_steps}};
    if (s.fluid) j["fluid"] = fluid_spec_to_json(*s.fluid);
    // Reported, not needed to rebuild the scene: the knobs it set are written above.
    if (!s.accuracy.empty()) j["accuracy"] = s.accuracy;
    return j.dump();
}

std::uint64_t preparation_hash(const Scene& s) {
    nlohmann::json j = nlohmann::json::parse(scene_to_json(s));
    j.erase("name");
    // The experiment's time knobs: the packing is compacted at preparation.c_dt.
    j["integration"].erase("c_dt");
    j.erase("accuracy");
    j["load"].erase("tau");
    j["load"].erase("p_inj");
    j.erase("fluid");
    j["preparation"]["algorithm"] = 3;  // bump when lay_out_layer or compact change
    std::uint64_t hash = 1469598103934665603ULL;  // FNV-1a
    for (unsigned char c : j.dump()) hash = (hash ^ c) * 1099511628211ULL;
    return hash;
}

namespace {
constexpr int kBenchmarkFluidInterval = 4;
constexpr double kBenchmarkDt = 0.04;

std::string benchmark_scene(int interior, double tau_over_sigma_n, const std::string& name) {
    // Contact law and time step of the LAMMPS peer benchmark (shared/peers/lammps):
    // kt = 2/7 kn, restitution 0.7, dt = t0/25, skin 0.2. The packing is
    // compacted at that same step, as it was before the preparation had a step
    // of its own, so that these scenes keep their packings and the states
    // documented for them (docs/performance.md); the expression is parse_scene's
    // conversion of dt, so the step is the same bits.
    const Scene defaults;
    const double preparation_c_dt = kBenchmarkDt / std::sqrt(defaults.m_min() / defaults.contact.k_n);
    nlohmann::json j = {
        {"name", name},
        {"grains", {{"interior", interior}, {"aspect", 1.0}, {"seed", 1}}},
        {"contact", {{"kt_over_kn", 2.0 / 7.0}, {"restitution", 0.7}, {"mu_g", 0.5}}},
        {"integration", {{"dt", kBenchmarkDt}, {"skin", 0.2}}},
        {"load", {{"sigma_n", 1e-3}, {"tau_over_sigma_n", tau_over_sigma_n}}},
        {"preparation", {{"c_dt", preparation_c_dt}}}};
    return j.dump();
}
}  // namespace

std::optional<std::string> builtin_scene_json(const std::string& name) {
    if (name == "default") return std::string(R"({"name": "default"})");
    // The demo's wet layer (python -m gouge demo, docs/results.md): SPEC defaults
    // except 600 interior grains (l/h = 1, about 24 d̄ on a side), so that a
    // setup-B loop fits in 10 minutes on two shared cores, and the reference
    // fluid (beta = 1e-9 1/Pa, eta = 1e-3 Pa·s, the defaults). k_c = 1e-6 d̄²
    // (1e-10 m²) makes pore-pressure diffusion fast against momentum: the ratio
    // of the diffusion time 4h²/(pi² D) to zeta_v = 4 rho_s nu h²/(pi² sigma_n'
    // lambda) is D_m/D with D_m = sigma_n' lambda/(rho_s nu) (independent of h).
    // With D = k/(beta eta phi) ≈ 2.5 d̄²/t0 (Carman–Kozeny at phi2 = 0.18) and
    // lambda = 81–233 t0 (the reference's dry and wet fits), nu = 0.82,
    // sigma_n' ≤ 1e-3 E, the ratio is 0.02–0.06.
    if (name == "default-wet")
        return std::string(R"({"name": "default-wet", "grains": {"interior": 600}, "fluid": {"k_c": 1e-6}})");
    static const std::map<std::string, int> sizes = {
        {"dry-1k", 1000}, {"dry-4k", 4000}, {"dry-16k", 16000}, {"dry-64k", 64000}};
    for (const auto& [base, n] : sizes) {
        if (name == base) return benchmark_scene(n, 0.2, name);
        if (name == base + "-sliding") return benchmark_scene(n, 0.35, name);
    }
    // Wet forms: the dry layer with the reference fluid (beta, eta defaults) and
    // the default k_c = 3e-6 d̄² (3e-10 m²), for which the diffusion time is about
    // 1% of the momentum time zeta_v (docs/fluid.md, with lambda ≈ 110 t0 measured
    // on dry-4k-sliding). P_inj = 0, so that the effective stress, and with it the
    // grain dynamics, is that of the dry benchmark. The fluid steps every
    // kBenchmarkFluidInterval DEM steps: 0.16 t0, a quarter of the diffusion time
    // across one grid cell (Delta²/D ≈ 0.57 t0) and 1/1500 of the layer's
    // (docs/decisions.md: why, and what it changes).
    static const std::map<std::string, int> wet_sizes = {{"wet-1k", 1000}, {"wet-4k", 4000}, {"wet-16k", 16000}};
    for (const auto& [base, n] : wet_sizes) {
        for (const bool sliding : {false, true}) {
            const std::string full = sliding ? base + "-sliding" : base;
            if (name != full) continue;
            nlohmann::json j = nlohmann::json::parse(benchmark_scene(n, sliding ? 0.35 : 0.2, name));
            j["fluid"] = {{"k_c", 3.0e-6}, {"permeability", "carman_kozeny"}, {"solver", "implicit"},
                          {"n_f", kBenchmarkFluidInterval}};
            return j.dump();
        }
    }
    return std::nullopt;
}

std::string builtin_scene_names() {
    return "default, default-wet, dry-1k, dry-4k, dry-16k, dry-64k, wet-1k, wet-4k, wet-16k, and each dry-*/wet-* "
           "with -sliding";
}

}  // namespace gouge
