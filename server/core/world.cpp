#include "core/world.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "core/grains/contacts.h"
#include "core/fluid/coupling_factory.h"
#include "core/fluid/pore_fluid.h"
#include "core/grains/integrate.h"
#include "core/rounding.h"

namespace gouge {


World::World(const Scene& scene, Grains grains, TopWall wall)
    : scene_(scene),
      law_{scene.contact.k_n, scene.contact.kt_over_kn * scene.contact.k_n, scene.contact.gamma_n,
           scene.contact.mu_g},
      grains_(std::move(grains)),
      wall_(std::move(wall)),
      builder_(scene.box_length(), scene.integration.skin, scene.grains.d_max),
      loads_{scene.load.sigma_n, scene.load.tau, scene.load.p_inj},
      box_length_(scene.box_length()),
      dt_(scene.dt()),
      pool_(std::make_unique<ThreadPool>(scene.integration.threads > 0 ? scene.integration.threads : 1)) {
    set_reference();
    place_top_wall_grains();
    builder_.rebuild(grains_, list_, law_, pool_.get());
    compute_contact_forces(grains_, list_, law_, box_length_, 0.0);
    // A wet scene: the pore fluid starts at p_initial and pushes at once.
    if (auto coupling = make_coupling(scene_, grains_, wall_, box_length_, FluidState{})) {
        coupling->push_at_once(grains_, wall_, loads_, box_length_);
        set_coupling(std::move(coupling));
    }
    sum_top_wall_forces();
}

World::World(const Scene& scene, WorldState state)
    : scene_(scene),
      law_{scene.contact.k_n, scene.contact.kt_over_kn * scene.contact.k_n, scene.contact.gamma_n,
           scene.contact.mu_g},
      grains_(std::move(state.grains)),
      wall_(std::move(state.wall)),
      list_(std::move(state.neighbours)),
      builder_(scene.box_length(), scene.integration.skin, scene.grains.d_max),
      loads_(state.loads),
      box_length_(scene.box_length()),
      dt_(scene.dt()),
      step_(state.step),
      time_(state.time),
      reference_x_(state.reference_x),
      reference_z_(state.reference_z),
      pool_(std::make_unique<ThreadPool>(scene.integration.threads > 0 ? scene.integration.threads : 1)) {
    // Forces were saved with the state; the fluid continues from its own (or starts fresh).
    if (auto coupling = make_coupling(scene_, grains_, wall_, box_length_, state.fluid))
        set_coupling(std::move(coupling));
}

void World::set_coupling(std::unique_ptr<Coupling> coupling) {
    complete_step();
    coupling_ = std::move(coupling);
    if (coupling_) coupling_->use_pool(pool_.get());
}

void World::set_threads(int threads) {
    complete_step();
    if (threads == pool_->size()) return;
    pool_ = std::make_unique<ThreadPool>(threads);
    if (coupling_) coupling_->use_pool(pool_.get());
}

WorldState World::export_state() const {
    complete_step();
    WorldState state{grains_, wall_, list_, loads_, step_, time_, reference_x_, reference_z_, {}};
    if (const FluidState* fluid = fluid_state()) state.fluid = *fluid;
    return state;
}

// The fluid as the completed step left it (its held forces are added, and
// computed on a fluid step, in the step's tail).
const Coupling* World::coupling() const {
    complete_step();
    return coupling_.get();
}
const PoreFluid* World::pore_fluid() const { return dynamic_cast<const PoreFluid*>(coupling()); }
PoreFluid* World::mutable_pore_fluid() {
    complete_step();
    return dynamic_cast<PoreFluid*>(coupling_.get());
}

// body(part, begin, end) on each thread's range of the interior grains,
// ranges sized by the threads' measured times (BalancedSplit): thread t's
// range starts near the grains whose forces it computed in the last contact
// pass, but the loop also finishes the put-off sums, all in the last range,
// and the threads' cores need not be equally fast.
template <class Body>
void World::on_interior_ranges(Body&& body) {
    const int n = grains_.n_interior;
    interior_split_.prepare(pool_->size());
    pool_->run_affine([&](int part) {
        const auto started = std::chrono::steady_clock::now();
        int begin, end;
        interior_split_.range(part, n, begin, end);
        if (begin < end) body(part, begin, end);
        interior_split_.record(part, std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
    });
    interior_split_.loop_done();
}

// One velocity-Verlet step; each stage is timed (gouge-bench prints the shares).
// The interior grains' loops run on the pool in ranges of grains; every
// per-grain result is computed exactly as by one thread, and the walls (one
// body) are done on the calling thread between the parallel loops. The first
// half-kick, the drift and the rebuild check's displacements share one
// parallel loop (each loop costs a dispatch of the pool and a wait for the
// slowest thread), and on a layer without damping that loop also ends the
// step before: the put-off contact sums, the coupling's forces and the
// second half-kick (tail_pending_). A step is then two parallel loops, dry
// or wet, where it was three dry and four wet.
void World::step() {
    const int n = grains_.n_interior;
    bool rebuild = false;
    {
        StageTimer::Scope t(timer_, Stage::integrate);
        const double skin_speed = builder_.skin() / dt_;
        std::atomic<int> too_fast{0};
        part_max_.assign(pool_->size(), 0.0);
        const bool finish_last = tail_pending_;
        on_interior_ranges([&](int part, int begin, int end) {
            if (finish_last) finish_interior_forces(begin, end);
            const StepStart start = start_interior(begin, end, finish_last, skin_speed);
            if (start.not_slower) too_fast += start.not_slower;
            part_max_[part] = start.largest_displacement_squared;
        });
        tail_pending_ = false;
        kick_wall(0.5 * dt_);
        drift_wall();
        if (too_fast > 0 || count_not_slower_than(1, skin_speed, &wall_.vx, &wall_.vz) > 0)
            throw std::runtime_error(describe_motion_beyond_skin());
        // A max does not depend on the order: any partition gives the same answer.
        double largest = largest_displacement_squared(n, grains_.size());
        for (double m : part_max_) largest = std::max(largest, m);
        rebuild = largest > builder_.rebuild_threshold();
    }
    {
        StageTimer::Scope t(timer_, Stage::neighbours);
        if (rebuild) builder_.rebuild(grains_, list_, law_, pool_.get());
    }
    {
        StageTimer::Scope t(timer_, Stage::contacts);
        // A coupling's own update (the fluid step) reads no force: it runs on
        // this thread beside the contact pass, whose blocks the other threads
        // start on (and the caller joins when it is done).
        std::function<void()> beside;
        if (coupling_) beside = [&] { coupling_->prepare(grains_, wall_, loads_, dt_, step_); };
        // Nothing after this reads the interior grains' forces or velocities
        // in this step: the rest of their step (put-off sums, the coupling's
        // forces, second half-kick) is left to the next step's first loop,
        // one parallel loop instead of two or three (complete_step). The
        // walls' grains are finished now, for the top wall's sum below.
        start_contact_forces(grains_, list_, law_, box_length_, dt_, *pool_, *contact_scratch_, beside);
        finish_contact_forces(grains_, *contact_scratch_, n, grains_.size());
    }
    if (coupling_) {
        StageTimer::Scope t(timer_, Stage::fluid);
        coupling_->apply(grains_, wall_, loads_, box_length_, dt_, step_);
    }
    tail_pending_ = true;
    // Damping reads the top wall's velocity of this step: the tail runs now.
    if (damping_rate_ > 0) {
        StageTimer::Scope t(timer_, Stage::integrate);
        complete_step();
    }
    {
        StageTimer::Scope t(timer_, Stage::walls);
        sum_top_wall_forces();
    }
    {
        StageTimer::Scope t(timer_, Stage::integrate);
        kick_wall(0.5 * dt_);
    }
    ++step_;
    time_ += dt_;
}

// The rest of the last step of interior grains [begin, end), where that
// step left them (World::step): their put-off contact sums, the damping,
// the coupling's forces and the second half-kick, in that order.
void World::finish_interior(int begin, int end) {
    finish_interior_forces(begin, end);
    kick_interior(begin, end, 0.5 * dt_);
}

void World::finish_interior_forces(int begin, int end) {
    finish_contact_forces(grains_, *contact_scratch_, begin, end);
    if (damping_rate_ > 0) damp_interior(begin, end);
    if (coupling_) coupling_->add_grain_forces(grains_, begin, end);
}

// Logically const: the state a reader sees is the completed step, whether
// its last loop ran in it or is still to run.
void World::complete_step() const {
    if (!tail_pending_) return;
    World& self = const_cast<World&>(*this);
    self.on_interior_ranges([&](int, int begin, int end) { self.finish_interior(begin, end); });
    tail_pending_ = false;
}

// Why a step was refused by the skin guard: the fastest body (an interior
// grain or the top wall) and how far it went. Past the skin in one step, the
// neighbour list and the contact springs no longer describe the packing, and
// the next rebuild would bin whatever positions the blow-up produced.
std::string World::describe_motion_beyond_skin() const {
    const Grains& g = grains_;
    std::string what = "the top wall";
    double speed = std::hypot(wall_.vx, wall_.vz);
    for (int i = 0; i < g.n_interior && std::isfinite(speed); ++i) {
        const double s = std::hypot(g.vx[i], g.vz[i]);
        if (!(s <= speed)) {
            speed = s;
            what = "grain " + std::to_string(g.id[i]);
        }
    }
    char text[400];
    if (!std::isfinite(speed))
        std::snprintf(text, sizeof text, "%s has a non-finite velocity at step %ld", what.c_str(), step_);
    else
        std::snprintf(text, sizeof text,
                      "%s moved %.3g d̄ in step %ld, more than the neighbour skin integration.skin = %.3g d̄ "
                      "allows in one step (its speed %.3g d̄/t0 against skin/dt = %.3g d̄/t0): the motion "
                      "is beyond what the time step resolves; lower integration.c_dt (now %.3g) or "
                      "change the load in smaller steps",
                      what.c_str(), speed * dt_, step_, builder_.skin(), speed, builder_.skin() / dt_,
                      scene_.integration.c_dt);
    return text;
}

// Of grains [begin, end) since the last neighbour build, squared.
double World::largest_displacement_squared(int begin, int end) const {
    const Grains& g = grains_;
    if (begin >= end) return 0.0;
    return max_displacement_squared(end - begin, box_length_, g.x.data() + begin, g.z.data() + begin,
                                    g.x_ref.data() + begin, g.z_ref.data() + begin);
}

void World::kick_interior(int begin, int end, double half_dt) {
    Grains& g = grains_;
    kick_columns(end - begin, half_dt, g.vx.data() + begin, g.vz.data() + begin, g.omega.data() + begin,
                 g.fx.data() + begin, g.fz.data() + begin, g.torque.data() + begin, g.inv_mass.data() + begin,
                 g.inv_inertia.data() + begin);
}

StepStart World::start_interior(int begin, int end, bool tail, double skin_speed) {
    Grains& g = grains_;
    return start_step_columns(end - begin, tail, 0.5 * dt_, dt_, skin_speed, box_length_, g.x.data() + begin,
                              g.z.data() + begin, g.theta.data() + begin, g.vx.data() + begin, g.vz.data() + begin,
                              g.omega.data() + begin, g.fx.data() + begin, g.fz.data() + begin,
                              g.torque.data() + begin, g.inv_mass.data() + begin, g.inv_inertia.data() + begin,
                              g.x_ref.data() + begin, g.z_ref.data() + begin);
}

void World::kick_wall(double half_dt) {
    if (!wall_.held) {
        wall_.vx += half_dt * wall_.fx / wall_.mass;
        wall_.vz += half_dt * wall_.fz / wall_.mass;
    }
}

// Fused as GCC compiled this update inside the single-threaded step before
// it was split into stages (core/rounding.h): the documented runs' bits.
void World::drift_wall() {
    if (!wall_.held) {
        wall_.x = plus_product(wall_.x, dt_, wall_.vx);
        wall_.z = plus_product(wall_.z, dt_, wall_.vz);
    }
    place_top_wall_grains();
}

// Top-wall grains follow the body; x is taken modulo l (pairs use the nearest image).
void World::place_top_wall_grains() {
    const int begin = grains_.top_begin();
    const double x0 = wall_.x - box_length_ * std::floor(wall_.x / box_length_);
    for (int k = 0; k < grains_.n_top; ++k) {
        const int i = begin + k;
        grains_.x[i] = x0 + wall_.grain_dx[k];
        grains_.z[i] = wall_.z + wall_.grain_dz[k];
        grains_.vx[i] = wall_.held ? 0.0 : wall_.vx;
        grains_.vz[i] = wall_.held ? 0.0 : wall_.vz;
    }
}

// Preparation damping acts on each grain's velocity relative to the affine
// field of the walls (v_wall·(z − z_b)/(Z − z_b)), so it calms the packing
// without resisting its compaction; the top wall's own velocity is damped in
// sum_top_wall_forces, which caps its approach speed at sigma_n·l/(rate·M).
void World::damp_interior(int begin, int end) {
    const double z_b = grains_.n_bottom ? grains_.z[grains_.bottom_begin()] : 0.0;
    const double inv_span = 1.0 / std::max(wall_.z - z_b, 1.0);
    for (int i = begin; i < end; ++i) {
        const double s = std::clamp((grains_.z[i] - z_b) * inv_span, 0.0, 1.0);
        grains_.fx[i] -= damping_rate_ * grains_.mass[i] * (grains_.vx[i] - s * wall_.vx);
        grains_.fz[i] -= damping_rate_ * grains_.mass[i] * (grains_.vz[i] - s * wall_.vz);
        grains_.torque[i] -= damping_rate_ * grains_.mass[i] * grains_.radius[i] * grains_.radius[i] *
                             0.4 * grains_.omega[i];
    }
}

// Force on the top wall: its grains' contacts plus the applied loads (stress × l × d̄).
void World::sum_top_wall_forces() {
    double fx = 0.0, fz = 0.0;
    const int begin = grains_.top_begin();
    for (int k = 0; k < grains_.n_top; ++k) {
        fx += grains_.fx[begin + k];
        fz += grains_.fz[begin + k];
    }
    wall_.contact_fx = fx;
    wall_.contact_fz = fz;
    wall_.fx = fx + loads_.tau * box_length_;
    wall_.fz = fz - loads_.sigma_n * box_length_ + wall_.fluid_fz;
    if (damping_rate_ > 0) {
        wall_.fx -= damping_rate_ * wall_.mass * wall_.vx;
        wall_.fz -= damping_rate_ * wall_.mass * wall_.vz;
    }
}

void World::rebuild_neighbours() {
    complete_step();
    builder_.rebuild(grains_, list_, law_, pool_.get());
}

void World::hold_top_wall(bool held) {
    wall_.held = held;
    if (held) {
        wall_.vx = 0.0;
        wall_.vz = 0.0;
    }
    place_top_wall_grains();
}

std::uint64_t World::state_hash() const {
    complete_step();
    std::uint64_t hash = 1469598103934665603ULL;
    auto mix = [&hash](const void* data, std::size_t bytes) {
        const auto* p = static_cast<const unsigned char*>(data);
        for (std::size_t k = 0; k < bytes; ++k) hash = (hash ^ p[k]) * 1099511628211ULL;
    };
    auto mix_column = [&](const char*, const auto& column) {
        mix(column.data(), column.size() * sizeof(column[0]));
    };
    grains_.for_each_field(mix_column);
    list_.for_each_field(mix_column);
    wall_.for_each_field(mix_column);
    const double wall_state[] = {wall_.x, wall_.z, wall_.vx, wall_.vz, wall_.fx, wall_.fz};
    mix(wall_state, sizeof wall_state);
    mix(&step_, sizeof step_);
    mix(&time_, sizeof time_);
    if (const FluidState* fluid = fluid_state()) {
        fluid->for_each_field(mix_column);
        const int shape[] = {fluid->nx, fluid->nz};
        mix(shape, sizeof shape);
        mix(&fluid->height, sizeof(double));
    }
    return hash;
}

}  // namespace gouge
