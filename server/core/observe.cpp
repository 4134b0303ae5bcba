#include "core/observe.h"

#include <cmath>

#include "core/grains/contacts.h"
#include "core/parallel/thread_pool.h"

namespace gouge {

namespace {
double bottom_row_z(const Grains& g) {
    double sum = 0.0;
    for (int k = 0; k < g.n_bottom; ++k) sum += g.z[g.bottom_begin() + k];
    return g.n_bottom ? sum / g.n_bottom : 0.0;
}

double top_row_z(const Grains& g) {
    double sum = 0.0;
    for (int k = 0; k < g.n_top; ++k) sum += g.z[g.top_begin() + k];
    return g.n_top ? sum / g.n_top : 0.0;
}
}  // namespace

Observables observe(const World& world, ContactCount contacts) {
    const Grains& g = world.grains();
    const TopWall& wall = world.top_wall();
    const Loads& loads = world.loads();
    Observables o;
    o.step = world.step_count();
    o.time = world.time();
    o.tau = loads.tau;
    o.sigma_n = loads.sigma_n;
    o.p_inj = loads.p_inj;
    o.sigma_eff = loads.sigma_n - loads.p_inj;
    o.mu = o.sigma_eff > 0 ? loads.tau / o.sigma_eff : 0.0;
    o.velocity = wall.vx;
    o.velocity_z = wall.vz;
    o.slip = wall.x - world.reference_x();
    o.dilation = wall.z - world.reference_z();
    o.thickness = top_row_z(g) - bottom_row_z(g) - 1.0;
    o.shear_rate = o.thickness > 0 ? o.velocity / o.thickness : 0.0;
    double area = 0.0, ke = 0.0;
    for (int i = 0; i < g.n_interior; ++i) {
        area += M_PI * g.radius[i] * g.radius[i];
        const double inertia = 0.4 * g.mass[i] * g.radius[i] * g.radius[i];
        ke += 0.5 * g.mass[i] * (g.vx[i] * g.vx[i] + g.vz[i] * g.vz[i]) +
              0.5 * inertia * g.omega[i] * g.omega[i];
    }
    ke += 0.5 * wall.mass * (wall.vx * wall.vx + wall.vz * wall.vz);
    o.kinetic_energy = ke;
    o.porosity = 1.0 - area / (world.box_length() * o.thickness);
    o.wall_contact_fx = wall.contact_fx;
    o.wall_contact_fz = wall.contact_fz;
    if (const Coupling* fluid = world.coupling()) {
        const FluidReadings f = fluid->read(wall, loads);
        o.mean_pressure = f.mean_pressure;
        o.top_pressure = f.top_pressure;
        o.bottom_flux = f.bottom_flux;
        o.diffusivity = f.diffusivity;
        o.diffusion_time = f.diffusion_time;
        o.clamped_porosity_nodes = f.clamped_porosity_nodes;
    }

    if (contacts == ContactCount::skipped) {
        o.coordination = o.coordination_no_rattlers = o.rattler_fraction = std::nan("");
        return o;
    }

    // Coordination: touching pairs per interior grain (wall contacts count).
    // Rattlers carry no load: an interior grain with fewer than 2 contacts cannot
    // be in frictional force balance. Removing one can make its neighbours
    // rattlers, so removal sweeps the touching pairs until nothing changes
    // (two or three sweeps in practice). Buffers are reused: the service calls
    // this at its streaming cadence.
    //
    // The touching test runs on the world's threads, each on a run of rows
    // with its own counts; counts are integers, so their sum is exact in any
    // order, and the runs' pairs are joined in row order: the same result
    // for any thread count.
    const double l = world.box_length(), inv_l = 1.0 / l;
    const NeighbourList& list = world.neighbours();
    thread_local std::vector<std::pair<int, int>> touching_buffer;
    thread_local std::vector<int> count_buffer;
    thread_local std::vector<char> rattler_buffer;
    thread_local std::vector<std::vector<std::pair<int, int>>> part_touching_buffer;
    thread_local std::vector<std::vector<int>> part_count_buffer;
    auto& touching = touching_buffer;  // one thread-local lookup, not one per access
    auto& count = count_buffer;
    auto& rattler = rattler_buffer;
    ThreadPool& pool = world.pool();
    const int n = g.size(), parts = pool.size();
    auto& part_touching = part_touching_buffer;
    auto& part_count = part_count_buffer;
    part_touching.resize(parts);
    part_count.resize(parts);
    pool.run(parts, [&](int part) {
        int begin, end;
        range_of_part(n, parts, part, 1, begin, end);
        auto& pairs = part_touching[part];
        auto& counts = part_count[part];
        pairs.clear();
        counts.assign(n, 0);
        for (int i = begin; i < end; ++i)
            for (int k = list.row_start[i]; k < list.row_start[i + 1]; ++k) {
                const int j = list.partner[k];
                const double dx = periodic_dx(g.x[i] - g.x[j], l, inv_l), dz = g.z[i] - g.z[j];
                const double reach = g.radius[i] + g.radius[j];
                if (dx * dx + dz * dz < reach * reach) {
                    pairs.emplace_back(i, j);
                    ++counts[i];
                    ++counts[j];
                }
            }
    });
    // The first run's buffers become the totals (one thread: no copy at all).
    touching.swap(part_touching[0]);
    count.swap(part_count[0]);
    for (int part = 1; part < parts; ++part) {
        touching.insert(touching.end(), part_touching[part].begin(), part_touching[part].end());
        for (int i = 0; i < n; ++i) count[i] += part_count[part][i];
    }
    long total = 0;
    for (int i = 0; i < g.n_interior; ++i) total += count[i];
    o.coordination = g.n_interior ? static_cast<double>(total) / g.n_interior : 0.0;
    rattler.assign(g.size(), 0);
    for (bool changed = true; changed;) {
        changed = false;
        for (int i = 0; i < g.n_interior; ++i)
            if (!rattler[i] && count[i] < 2) rattler[i] = 1, changed = true;
        if (!changed) break;
        // Drop every pair with a rattler end from its partner's count, once.
        std::size_t kept_pairs = 0;
        for (const auto& [i, j] : touching) {
            if (rattler[i] || rattler[j]) {
                if (!rattler[i]) --count[i];
                if (!rattler[j]) --count[j];
            } else {
                touching[kept_pairs++] = {i, j};
            }
        }
        touching.resize(kept_pairs);
    }
    long kept = 0, kept_contacts = 0;
    for (int i = 0; i < g.n_interior; ++i)
        if (!rattler[i]) {
            ++kept;
            kept_contacts += count[i];
        }
    o.coordination_no_rattlers = kept ? static_cast<double>(kept_contacts) / kept : 0.0;
    o.rattler_fraction = g.n_interior ? 1.0 - static_cast<double>(kept) / g.n_interior : 0.0;
    return o;
}

DepthProfiles depth_profiles(const World& world, int bins) {
    const Grains& g = world.grains();
    const double z_face = bottom_row_z(g) + 0.5;
    const double h = top_row_z(g) - bottom_row_z(g) - 1.0;
    const double width = h / bins;
    DepthProfiles p;
    p.z.resize(bins);
    p.velocity_x.assign(bins, 0.0);
    p.shear_rate.assign(bins, 0.0);
    p.porosity.assign(bins, 1.0);
    std::vector<double> mass(bins, 0.0), area(bins, 0.0);
    for (int i = 0; i < g.n_interior; ++i) {
        int b = static_cast<int>(std::floor((g.z[i] - z_face) / width));
        b = std::min(std::max(b, 0), bins - 1);
        mass[b] += g.mass[i];
        p.velocity_x[b] += g.mass[i] * g.vx[i];
        area[b] += M_PI * g.radius[i] * g.radius[i];
    }
    for (int b = 0; b < bins; ++b) {
        p.z[b] = (b + 0.5) * width;
        if (mass[b] > 0) p.velocity_x[b] /= mass[b];
        p.porosity[b] = 1.0 - area[b] / (width * world.box_length());
    }
    for (int b = 0; b < bins; ++b) {
        const int lo = std::max(b - 1, 0), hi = std::min(b + 1, bins - 1);
        if (hi > lo) p.shear_rate[b] = (p.velocity_x[hi] - p.velocity_x[lo]) / (p.z[hi] - p.z[lo]);
    }
    // Pore pressure: the fluid grid's row means, linearly interpolated to the
    // bin centres (both measured from the bottom wall face).
    const FluidReadings f = world.coupling() ? world.coupling()->read(world.top_wall(), world.loads()) : FluidReadings{};
    if (!f.row_pressure.empty()) {
        p.pressure.resize(bins);
        for (int b = 0; b < bins; ++b) {
            const double zb = p.z[b];
            std::size_t r = 0;
            while (r + 2 < f.row_z.size() && f.row_z[r + 1] < zb) ++r;
            const double span = f.row_z.size() > 1 ? f.row_z[r + 1] - f.row_z[r] : 0.0;
            const double s = span > 0 ? std::clamp((zb - f.row_z[r]) / span, 0.0, 1.0) : 0.0;
            p.pressure[b] = f.row_pressure.size() > 1 ? (1 - s) * f.row_pressure[r] + s * f.row_pressure[r + 1]
                                                      : f.row_pressure[0];
        }
    }
    return p;
}

double elastic_energy(const World& world) {
    const Grains& g = world.grains();
    const NeighbourList& list = world.neighbours();
    const ContactLaw& law = world.law();
    const double l = world.box_length(), inv_l = 1.0 / l;
    double energy = 0.0;
    for (int i = 0; i < g.size(); ++i)
        for (int k = list.row_start[i]; k < list.row_start[i + 1]; ++k) {
            const int j = list.partner[k];
            const double dx = periodic_dx(g.x[i] - g.x[j], l, inv_l), dz = g.z[i] - g.z[j];
            const double overlap = g.radius[i] + g.radius[j] - std::sqrt(dx * dx + dz * dz);
            if (overlap > 0) energy += 0.5 * law.k_n * overlap * overlap;
            energy += 0.5 * law.k_t * list.shear[k] * list.shear[k];
        }
    return energy;
}

}  // namespace gouge
