#include "core/fluid/model_choice.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "core/fluid/pore_fluid.h"
#include "core/observe.h"

namespace gouge {

namespace {
// What the consolidation test measured for a form (docs/accuracy.md, "The
// consolidation test, at rest": a ramped P_inj step on 8 packings of a
// 600-grain layer at rest, k_c = 3e-8 d̄², M from a drained step of σ_n):
// the largest misses of the step, and whether 7 of 8 were within 0.05.
// Empty for a form not measured.
struct Measured {
    const char* miss = nullptr;
    bool passes = false;
};

// The grains' drag (single_grain) on cells of 2 d̄ (the form that passes)
// and 1 d̄.
constexpr const char* kPassingForm =
    "fluid.coupling \"compact\", grid \"cells\", spacing 2, grain_drag true, grain_drag_law \"single_grain\"";
constexpr const char* kPassingFormMiss =
    "0.020–0.048 of the step on 7 of 8 packings (the eighth compacts during its drained step)";
constexpr const char* kFineFormMiss =
    "0.022–0.055 of the step, within 0.05 on 5 of 8 packings (two of the others with compaction events)";

Measured measured(const FluidSpec& f) {
    if (!f.compact()) return f.grid == "wall_rows" && f.spacing == 2.0 ? Measured{"0.50–1.7"} : Measured{};
    if (f.grid != "cells") return {};
    if (!f.grain_drag) {
        if (f.spacing == 1.0) return {"0.17–0.33"};
        if (f.spacing == 2.0) return {"0.37–0.72"};
        return {};
    }
    if (f.grain_drag_factor != 1.0 || f.grain_drag_law != "single_grain") return {};
    if (f.spacing == 2.0) return {kPassingFormMiss, true};
    if (f.spacing == 1.0) return {kFineFormMiss};
    return {};
}

// How the note names the form in force.
std::string form_text(const FluidSpec& f) {
    char text[160];
    std::snprintf(text, sizeof text, "%s coupling on %s of %g d̄", f.coupling.c_str(),
                  f.grid == "cells" ? "cells" : "wall rows", f.spacing);
    std::string out = text;
    if (!f.grain_drag) return out + ", no drag";
    out += ", the grains' drag (" + f.grain_drag_law;
    if (f.grain_drag_factor != 1.0) {
        char factor[32];
        std::snprintf(factor, sizeof factor, " times %g", f.grain_drag_factor);
        out += factor;
    }
    return out + ")";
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
    char text[720];
    std::snprintf(text, sizeof text,
                  "fluid.model %s: t_diff = %.3g t0 against zeta_v ~ %.3g t0 (lambda %.0f t0 assumed), "
                  "ratio %.2g; %s",
                  c.model.c_str(), c.diffusion_time, c.momentum_time, kAssumedLambda, c.ratio, verdict);
    c.note = text;
    const FluidSpec& f = *scene.fluid;
    // Where diffusion is slow against the grains the consolidation test
    // decides: the note gives the form's measured figure, and warns unless
    // the form passed.
    if (c.model == "coupled" && c.ratio >= kCouplingRatioLimit) {
        const Measured m = measured(f);
        c.coupling_poor = !m.passes;
        if (m.passes)
            std::snprintf(text, sizeof text,
                          "; at this ratio the consolidation test decides, and this form (%s) passed it: a P_inj "
                          "step at k_c 3e-8 d̄² followed the consolidation curve within %s (docs/accuracy.md)",
                          form_text(f).c_str(), m.miss);
        else if (m.miss)
            std::snprintf(text, sizeof text,
                          "; at this ratio this form (%s) lets the pressure reach the layer faster than flow "
                          "brings it: a P_inj step at k_c 3e-8 d̄² missed the consolidation curve by %s; %s "
                          "followed it within %s (docs/accuracy.md)",
                          form_text(f).c_str(), m.miss, kPassingForm, kPassingFormMiss);
        else
            std::snprintf(text, sizeof text,
                          "; at this ratio the consolidation test decides, and this form (%s) was not put to it; "
                          "%s passed it (docs/accuracy.md)",
                          form_text(f).c_str(), kPassingForm);
        c.note += text;
    }
    return c;
}

}  // namespace gouge
