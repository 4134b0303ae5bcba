#include "core/grains/grains.h"

namespace gouge {

void Grains::add(GrainKind k, double diameter, double px, double pz) {
    const double r = 0.5 * diameter;
    const double m = diameter * diameter * diameter;  // m = m̄·(d/d̄)³
    const double inertia = m * diameter * diameter / 10.0;
    x.push_back(px); z.push_back(pz);
    vx.push_back(0); vz.push_back(0); theta.push_back(0); omega.push_back(0);
    fx.push_back(0); fz.push_back(0); torque.push_back(0);
    radius.push_back(r); mass.push_back(m);
    // Wall grains are moved by their wall, never by their own forces.
    inv_mass.push_back(k == GrainKind::interior ? 1.0 / m : 0.0);
    inv_inertia.push_back(k == GrainKind::interior ? 1.0 / inertia : 0.0);
    x_ref.push_back(px); z_ref.push_back(pz);
    id.push_back(static_cast<std::int32_t>(id.size()));
    kind.push_back(k);
    if (k == GrainKind::interior) ++n_interior;
    if (k == GrainKind::bottom_wall) ++n_bottom;
    if (k == GrainKind::top_wall) ++n_top;
}

namespace {
template <class T>
void permute(std::vector<T>& column, const std::vector<std::int32_t>& order, std::vector<T>& scratch) {
    scratch.assign(column.begin(), column.begin() + static_cast<long>(order.size()));
    for (std::size_t k = 0; k < order.size(); ++k) column[k] = scratch[order[k]];
}
}  // namespace

void Grains::permute_prefix(const std::vector<std::int32_t>& order) {
    std::vector<double> scratch_d;
    std::vector<std::int32_t> scratch_i;
    std::vector<GrainKind> scratch_k;
    for_each_field([&](const char*, auto& column) {
        using T = typename std::decay_t<decltype(column)>::value_type;
        if constexpr (std::is_same_v<T, double>) permute(column, order, scratch_d);
        if constexpr (std::is_same_v<T, std::int32_t>) permute(column, order, scratch_i);
        if constexpr (std::is_same_v<T, GrainKind>) permute(column, order, scratch_k);
    });
    ++resorts;
}

}  // namespace gouge
