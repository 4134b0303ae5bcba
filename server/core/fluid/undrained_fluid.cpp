#include "core/fluid/undrained_fluid.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/fluid/fluid_grid.h"

namespace gouge {

namespace {
// The coupled model's floor on the grid height, kept so both see the same h.
constexpr double kMinHeight = 0.5;  // [d̄]

}  // namespace

void UndrainedFluid::measure_solid(const Grains& g) {
    bottom_face_ = bottom_face_z(g);
    solid_volume_ = solid_area_ = 0.0;
    for (int i = 0; i < g.n_interior; ++i) {
        const double r = g.radius[i];
        solid_volume_ += (4.0 / 3.0) * M_PI * r * r * r;
        solid_area_ += M_PI * r * r;
    }
}

UndrainedFluid::UndrainedFluid(const Scene& scene, const Grains& grains, const TopWall& wall, double box_length,
                               const FluidState& restored)
    : spec_(*scene.fluid), law_(find_permeability_law(spec_.permeability)), box_length_(box_length) {
    if (!law_) throw std::invalid_argument("unknown permeability law '" + spec_.permeability + "'");
    if (restored.empty()) {
        reset(grains, wall, spec_.p_initial);
        return;
    }
    if (restored.nx != 1 || restored.nz != 1 || restored.pressure.size() != 1 || restored.porosity.size() != 1 ||
        restored.porosity_2d.size() != 1)
        throw std::invalid_argument("restored fluid state has " + std::to_string(restored.pressure.size()) +
                                    " pressure nodes on a " + std::to_string(restored.nx) + "x" +
                                    std::to_string(restored.nz) +
                                    " grid; the undrained model keeps one (1x1): the state is of another model");
    measure_solid(grains);
    state_ = restored;
}

LumpedLayer UndrainedFluid::layer(const TopWall& wall) const {
    LumpedLayer l;
    l.height = std::max(kMinHeight, top_face_z(wall) - bottom_face_);
    const double volume = box_length_ * l.height;  // × d̄ of depth
    l.porosity = std::clamp(1.0 - solid_volume_ / volume, kPhiMin, kPhiMax);
    l.porosity_2d = std::clamp(1.0 - solid_area_ / volume, kPhi2Min, kPhi2Max);
    l.permeability = law_->k(l.porosity, l.porosity_2d, spec_.k_c);
    l.diffusivity = l.permeability / (spec_.eta * spec_.beta * l.porosity);
    l.diffusion_time = 4.0 * l.height * l.height / (M_PI * M_PI * l.diffusivity);
    return l;
}

void UndrainedFluid::reset(const Grains& grains, const TopWall& wall, double p) {
    measure_solid(grains);
    const LumpedLayer l = layer(wall);
    state_ = FluidState{};
    state_.pressure = {p};
    state_.porosity = {l.porosity};
    state_.porosity_2d = {l.porosity_2d};
    state_.nx = state_.nz = 1;
    state_.height = l.height;
    bottom_flux_ = 0.0;
}

// Backward Euler over the step:
//   (P' − P)/dt = −(P' − P_inj)/t_diff − (1/(βφ)) (h' − h)/(dt·h̄),
// t_diff and φ at the new height, h̄ the mean of the two heights.
void UndrainedFluid::apply(Grains&, TopWall& wall, const Loads& loads, double, double dt, long) {
    const LumpedLayer now = layer(wall);
    const double h_mean = 0.5 * (now.height + state_.height);
    const double strain = (now.height - state_.height) / h_mean;
    const double leak = dt / now.diffusion_time;
    const double p = (state_.pressure[0] + leak * loads.p_inj - strain / (spec_.beta * now.porosity)) / (1.0 + leak);
    // The same balance per unit length: βφh̄·(P' − P) + (h' − h) = flux·dt.
    bottom_flux_ = spec_.beta * now.porosity * h_mean * (loads.p_inj - p) / now.diffusion_time;
    state_.pressure[0] = p;
    state_.porosity[0] = now.porosity;
    state_.porosity_2d[0] = now.porosity_2d;
    state_.height = now.height;
    push_on_wall(wall);
}

FluidReadings UndrainedFluid::read(const TopWall& wall, const Loads&) const {
    const LumpedLayer l = layer(wall);
    FluidReadings r;
    r.mean_pressure = r.top_pressure = pressure();
    r.bottom_flux = bottom_flux();
    r.diffusivity = l.diffusivity;
    r.diffusion_time = l.diffusion_time;
    r.row_z = {0.0};
    r.row_pressure = {pressure()};
    return r;
}

}  // namespace gouge
