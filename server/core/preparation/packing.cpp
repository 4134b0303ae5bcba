#include "core/preparation/packing.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "core/observe.h"
#include "core/rng.h"

namespace gouge {

namespace {
double draw_diameter(Rng& rng, const GrainSpec& g) {
    if (g.d_std == 0.0 || g.d_min == g.d_max) return std::clamp(1.0, g.d_min, g.d_max);
    return rng.truncated_normal(1.0, g.d_std, g.d_min, g.d_max);
}

std::string scientific(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3e", value);
    return text;
}

double mean_ke_per_grain(const World& world) {
    return observe(world).kinetic_energy / std::max(1, world.grains().n_interior);
}
// Steps `world` `steps` times, telling `progress` after each step.
void run_watched(World& world, long steps, PreparationProgress& where, const PreparationCallback& progress) {
    for (long k = 0; k < steps; ++k) {
        world.step();
        ++where.steps;
        if (progress) progress(where);
    }
}

void grow_grains(World& world, long steps_per_increment, int increments, PreparationProgress& where,
                 const PreparationCallback& progress) {
    Grains& g = world.mutable_grains();
    // Interior grains carry the ids 0 .. n_interior − 1 (they are laid out first).
    std::vector<double> start(g.n_interior);
    bool shrunk = false;
    for (int i = 0; i < g.n_interior; ++i) {
        start[g.id[i]] = g.radius[i];
        shrunk |= g.radius[i] < 0.5 * std::cbrt(g.mass[i]) * (1 - 1e-12);
    }
    if (!shrunk) {
        where.steps += steps_per_increment * increments;  // as if grown: the step count is the same either way
        return;
    }
    const bool was_held = world.top_wall().held;
    world.hold_top_wall(true);
    for (int k = 1; k <= increments; ++k) {
        // Grains are re-sorted at rebuilds, so the start radius is recovered by id.
        Grains& grains = world.mutable_grains();
        for (int i = 0; i < grains.n_interior; ++i) {
            const double full = 0.5 * std::cbrt(grains.mass[i]);
            const double initial = start[grains.id[i]];
            grains.radius[i] = initial + (full - initial) * k / increments;
        }
        world.rebuild_neighbours();
        run_watched(world, steps_per_increment, where, progress);
    }
    world.hold_top_wall(was_held);
}
}  // namespace

namespace {
// Equal discs of d̄ in hexagonal rows, on a bottom wall row of equal discs and
// under a top one, each row shifted by half a disc from the one below:
// touching, so the top wall's load compresses them elastically and nothing
// rearranges.
World lay_out_lattice(const Scene& scene) {
    const int columns = scene.wall_grains_per_row();
    const int rows = scene.grains.interior / columns;
    const double row_spacing = std::sqrt(3.0) / 2.0;
    Grains g;
    for (int r = 1; r <= rows; ++r)
        for (int c = 0; c < columns; ++c) g.add(GrainKind::interior, 1.0, c + 0.5 + 0.5 * (r % 2), r * row_spacing);
    for (int c = 0; c < columns; ++c) g.add(GrainKind::bottom_wall, 1.0, c + 0.5, 0.0);
    const double top_z = (rows + 1) * row_spacing;
    const double top_shift = 0.5 * ((rows + 1) % 2);
    TopWall wall;
    wall.z = top_z;
    for (int c = 0; c < columns; ++c) {
        g.add(GrainKind::top_wall, 1.0, c + top_shift + 0.5, top_z);
        wall.grain_dx.push_back(c + top_shift + 0.5);
        wall.grain_dz.push_back(0.0);
        wall.mass += g.mass.back();
    }
    return World(scene, std::move(g), std::move(wall));
}
}  // namespace

World lay_out_layer(const Scene& scene) {
    if (scene.grains.lattice()) return lay_out_lattice(scene);
    const GrainSpec& spec = scene.grains;
    Rng rng(spec.seed);
    const double l = scene.box_length();
    const int n_wall = scene.wall_grains_per_row();
    const double wall_spacing = l / n_wall;
    // Hexagonal lattice at an area fraction near the dense one, so that compaction
    // needs only local rearrangement, not transport over a fraction of h (which
    // made preparation cost grow as N^1.5). To fit, grains start shrunk so that
    // the largest just clears its neighbours; compact() grows them back.
    const double layout_fraction = 0.78;
    const double mean_area = 0.25 * M_PI * scene.mean_d_squared();
    const double spacing = std::sqrt(mean_area / (layout_fraction * std::sqrt(3.0) / 2.0));
    const double shrink = std::min(1.0, 0.98 * spacing / spec.d_max);
    const double gap = spacing;
    const int columns = std::max(1, static_cast<int>(std::floor(l / gap)));
    const double column_spacing = l / columns;
    const double row_spacing = gap * std::sqrt(3.0) / 2.0;
    const int rows = (spec.interior + columns - 1) / columns;
    const double first_row_z = 0.5 * spec.d_max + 0.5 * gap + 0.5;

    Grains g;
    for (int r = 0, placed = 0; r < rows; ++r)
        for (int c = 0; c < columns && placed < spec.interior; ++c, ++placed) {
            const double px = (c + 0.25 + 0.5 * (r % 2)) * column_spacing;
            g.add(GrainKind::interior, draw_diameter(rng, spec), px, first_row_z + r * row_spacing);
        }
    for (int k = 0; k < n_wall; ++k) g.add(GrainKind::bottom_wall, draw_diameter(rng, spec), (k + 0.5) * wall_spacing, 0.0);
    const double top_z = first_row_z + (rows - 1) * row_spacing + 0.5 * gap + 0.5 * spec.d_max + 0.5;
    TopWall wall;
    wall.x = 0.0;
    wall.z = top_z;
    for (int k = 0; k < n_wall; ++k) {
        g.add(GrainKind::top_wall, draw_diameter(rng, spec), (k + 0.5) * wall_spacing, top_z);
        wall.grain_dx.push_back((k + 0.5) * wall_spacing);
        wall.grain_dz.push_back(0.0);
        wall.mass += g.mass.back();
    }
    // Small random velocities break the lattice's symmetry.
    for (int i = 0; i < g.n_interior; ++i) {
        g.radius[i] *= shrink;
        g.vx[i] = 0.01 * rng.normal();
        g.vz[i] = 0.01 * rng.normal();
    }
    return World(scene, std::move(g), std::move(wall));
}

PreparationReport compact(World& world, const PreparationCallback& progress) {
    const PreparationSpec& prep = world.scene().preparation;
    Loads loads = world.loads();
    loads.tau = 0.0;
    loads.p_inj = 0.0;
    world.set_loads(loads);
    const long chunk = 1000;
    PreparationProgress where;
    where.ke_target = prep.ke_per_grain;
    double ke = mean_ke_per_grain(world);
    // Stage 0: grow the grains back to their size (r = m^(1/3)/2, as m = d³)
    // between held walls, with damping, rebuilding the list after each increment
    // since a grown radius may reach past the skin.
    world.set_damping(prep.damping);
    where.stage = "growing";
    grow_grains(world, chunk / 4, 20, where, progress);
    // Stage 1: compaction under sigma_n with damping until the kinetic energy is tiny.
    where.stage = "compacting";
    for (; where.steps < prep.max_steps;) {
        run_watched(world, chunk, where, progress);
        ke = mean_ke_per_grain(world);
        where.kinetic_energy_per_grain = ke;
        if (where.steps >= 5 * chunk && ke < prep.ke_per_grain) break;
    }
    if (ke >= prep.ke_per_grain)
        throw std::runtime_error("preparation: the layer is not static after " + std::to_string(where.steps) +
                                 " steps (kinetic energy per grain " + scientific(ke) + " E·d̄³, asked below " +
                                 scientific(prep.ke_per_grain) +
                                 "); raise preparation.max_steps or preparation.ke_per_grain");
    // Stage 2: release the damping; only the contacts' own damping remains.
    world.set_damping(0.0);
    where.stage = "relaxing";
    run_watched(world, 2 * chunk, where, progress);
    ke = mean_ke_per_grain(world);
    where.kinetic_energy_per_grain = ke;
    if (progress) progress(where);
    const Observables o = observe(world);
    return {where.steps, ke, o.porosity, o.thickness};
}

void start_experiment(World& world) {
    const Scene& s = world.scene();
    world.set_loads({s.load.sigma_n, s.load.tau, s.load.p_inj});
    // A wet experiment starts from the scene's uniform pressure on a grid fitted to
    // the prepared layer (a cached packing may come from another scene).
    if (s.fluid) world.reset_fluid(s.fluid->p_initial);
    world.set_reference();
    world.set_clock(0, 0.0);
}

World prepare_layer(const Scene& scene, PreparationReport* report, const PreparationCallback& progress) {
    // Packings are prepared drained (dry): the same packing serves dry and wet
    // scenes alike (preparation_hash ignores the fluid); the wet world takes it over.
    // The packing is compacted at the preparation's own step, not the
    // experiment's, so that it is the same for every setting of the time knobs.
    Scene dry = scene;
    dry.fluid.reset();
    dry.integration.c_dt = scene.preparation.c_dt;
    World dry_world = lay_out_layer(dry);
    const PreparationReport r = compact(dry_world, progress);
    if (report) *report = r;
    World world(scene, dry_world.export_state());
    start_experiment(world);
    world.timer().reset();
    return world;
}

}  // namespace gouge
