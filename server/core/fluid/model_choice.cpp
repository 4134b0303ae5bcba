#include "core/fluid/model_choice.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "core/fluid/pore_fluid.h"
#include "core/observe.h"

namespace gouge {

namespace {
// The compact coupling on cells no wider than a grain: with the grains' drag
// the form that missed the consolidation test least (docs/accuracy.md).
bool best_form(const FluidSpec& f) { return f.compact() && f.grid == "cells" && f.spacing <= 1.0; }

// The misses of the consolidation test on 8 packings (docs/accuracy.md) of
// the drags measured on 1 d̄ cells; nullptr for a drag not measured.
const char* measured_miss(const FluidSpec& f) {
    if (!f.grain_drag) return "0.17–0.33";
    const bool mean = f.grain_drag_law == "mean_seepage";
    if (mean && f.grain_drag_factor == 1.0) return "0.08–0.23";
    if (mean && f.grain_drag_factor == 3.0) return "0.035–0.17";
    if (mean && f.grain_drag_factor == 10.0) return "0.014–0.12";
    if (!mean && f.grain_drag_factor == 1.0) return "0.04–0.17";
    return nullptr;
}

// How the note names the drag in force: law and factor where not the defaults.
std::string drag_text(const FluidSpec& f) {
    if (!f.grain_drag) return "";
    std::string text = ", the grains' drag";
    if (f.grain_drag_law != "mean_seepage") text += " (" + f.grain_drag_law + ")";
    if (f.grain_drag_factor != 1.0) {
        char factor[32];
        std::snprintf(factor, sizeof factor, " times %g", f.grain_drag_factor);
        text += factor;
    }
    return text;
}
}  // namespace

FluidModelChoice assess_fluid_model(const World& world) {
    FluidModelChoice c;
    const Scene& scene = world.scene();
    if (!scene.fluid) return c;
    c.model = scene.fluid->model;
    // The coupled and undrained models measure their own diffusion time; for
    // the drained one the grid it does not keep is built once, for this
    // estimate only.
    if (scene.fluid->drained()) {
        const PoreFluid probe(scene, world.grains(), world.top_wall(), world.box_length());
        c.diffusion_time = observe_fluid(probe).diffusion_time;
    } else {
        c.diffusion_time = world.coupling()->read(world.top_wall(), world.loads()).diffusion_time;
    }
    const Observables o = observe(world, ContactCount::skipped);
    const double rho_s = 6.0 / M_PI;  // m̄ = rho_s·pi·d̄³/6 = 1
    const double sigma_eff = o.sigma_eff > 0 ? o.sigma_eff : scene.load.sigma_n;
    c.momentum_time = 4.0 * rho_s * (1.0 - o.porosity) * o.thickness * o.thickness /
                      (M_PI * M_PI * sigma_eff * kAssumedLambda);
    c.ratio = c.diffusion_time / c.momentum_time;
    const bool drained_fits = c.ratio < kDrainedRatioLimit;
    const bool undrained_fits = c.ratio > kUndrainedRatioLimit;
    const bool undrained = scene.fluid->undrained();
    c.poor = (scene.fluid->drained() && !drained_fits) || (undrained && !undrained_fits);
    const char* verdict;
    if (c.poor && undrained)
        verdict = "the undrained model is a poor choice here: the pressure diffuses within the "
                  "grains' motion, so its field is not uniform, and only \"coupled\" shows it";
    else if (c.poor)
        verdict = "the drained model is a poor choice here: the pore pressure lags the grains "
                  "(dilatancy hardening, delayed failure) and only \"coupled\" shows it";
    else if (undrained)
        verdict = "the undrained limit applies (ratio above 100: dilation within the error of the "
                  "coupled model's there, docs/fluid.md)";
    else if (scene.fluid->drained())
        verdict = "the drained limit applies (ratio below 1e-3)";
    else if (drained_fits)
        verdict = "\"drained\" would give the same at a dry step's cost (ratio below 1e-3)";
    else if (undrained_fits)
        verdict = "the pressure lags the grains here; \"undrained\" (one pressure for the layer, a dry "
                  "step's cost) gives the coupled dilation above a ratio of 100";
    else
        verdict = "the pressure lags the grains here: \"coupled\" is the model";
    char text[480];
    std::snprintf(text, sizeof text,
                  "fluid.model %s: t_diff = %.3g t0 against zeta_v ~ %.3g t0 (lambda %.0f t0 assumed), "
                  "ratio %.2g; %s",
                  c.model.c_str(), c.diffusion_time, c.momentum_time, kAssumedLambda, c.ratio, verdict);
    c.note = text;
    const FluidSpec& f = *scene.fluid;
    // No form passes the consolidation test at this ratio yet; the note says
    // by how much the one in force, and the best one, miss it.
    c.coupling_poor = c.model == "coupled" && c.ratio >= kCouplingRatioLimit;
    if (c.coupling_poor) {
        if (best_form(f) && measured_miss(f))
            std::snprintf(text, sizeof text,
                          "; at this ratio the pressure still reaches the layer faster than flow brings it: on "
                          "this form (compact coupling, cells of %.3g d̄%s) a P_inj step at k_c 3e-8 d̄² missed the "
                          "consolidation curve by %s of the step on 8 packings (docs/accuracy.md)%s",
                          f.spacing, drag_text(f).c_str(), measured_miss(f),
                          f.grain_drag ? "" : "; fluid.grain_drag true missed it by 0.08–0.23");
        else if (best_form(f))
            std::snprintf(text, sizeof text,
                          "; at this ratio the forms put to the consolidation test let the pressure reach the "
                          "layer faster than flow brings it; this one (compact coupling, cells of %.3g d̄%s) was "
                          "not measured (docs/accuracy.md lists the forms that were)",
                          f.spacing, drag_text(f).c_str());
        else
            std::snprintf(text, sizeof text,
                          "; at this ratio the %s coupling on %s of %.3g d̄ lets a change of P_inj reach the layer "
                          "faster than flow brings it (a P_inj step at k_c 3e-8 d̄² missed the consolidation "
                          "curve by 0.37–1.7 of the step on 2 d̄ grids); fluid.coupling \"compact\" with "
                          "fluid.grid \"cells\", fluid.spacing 1 and fluid.grain_drag true missed it least, "
                          "by 0.08–0.23 (docs/accuracy.md)",
                          f.coupling.c_str(), f.grid == "cells" ? "cells" : "wall rows", f.spacing);
        c.note += text;
    }
    return c;
}

}  // namespace gouge
