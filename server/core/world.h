#pragma once
// One simulated layer: grains, walls, contact history, loads and clock.
// World::step() advances it by one velocity-Verlet step; loads may change
// between any two steps. No I/O here. The step may run on several threads
// (set_threads): every result is the same bits for any thread count.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "core/grains/contact_law.h"
#include "core/grains/contacts.h"
#include "core/fluid/coupling.h"
#include "core/fluid/fluid_state.h"
#include "core/grains/grains.h"
#include "core/grains/integrate.h"
#include "core/grains/neighbours.h"
#include "core/parallel/balanced_split.h"
#include "core/parallel/thread_pool.h"
#include "core/scene/scene.h"
#include "core/stage_timer.h"
#include "core/grains/walls.h"

namespace gouge {

class PoreFluid;

// Everything that evolves, exported and restored bit for bit (checkpoints,
// prepared packings).
struct WorldState {
    Grains grains;
    TopWall wall;
    NeighbourList neighbours;
    Loads loads;
    long step = 0;
    double time = 0.0;
    double reference_x = 0.0, reference_z = 0.0;
    FluidState fluid;  // empty for a dry world
};

class World {
public:
    // A world from a laid-out (or restored) set of grains and top wall.
    World(const Scene& scene, Grains grains, TopWall wall);
    // A world continuing exactly from a saved state of the same scene.
    World(const Scene& scene, WorldState state);
    WorldState export_state() const;

    void step();
    void run(long steps) {
        for (long k = 0; k < steps; ++k) step();
    }

    const Scene& scene() const { return scene_; }
    // The grains as the last step left them (complete_step). A reference
    // kept across a step shows the interior grains' forces and velocities
    // part-way through it: take it again after stepping.
    const Grains& grains() const {
        complete_step();
        return grains_;
    }
    const TopWall& top_wall() const { return wall_; }
    const NeighbourList& neighbours() const { return list_; }
    const ContactLaw& law() const { return law_; }
    const Loads& loads() const { return loads_; }
    double box_length() const { return box_length_; }
    double dt() const { return dt_; }
    long step_count() const { return step_; }
    double time() const { return time_; }
    const StageTimer& timer() const { return timer_; }
    StageTimer& timer() { return timer_; }
    bool has_coupling() const { return coupling_ != nullptr; }
    // The pore fluid of a wet scene; nullptr for a dry one.
    const PoreFluid* pore_fluid() const;
    PoreFluid* mutable_pore_fluid();
    // The fluid model in force (pore_fluid() or another); nullptr for a dry world.
    const Coupling* coupling() const;
    // The fluid at a uniform pressure p on the layer as it is now.
    void reset_fluid(double p) {
        complete_step();
        if (coupling_) coupling_->reset(grains_, wall_, p);
    }
    // Top-wall position that slip and dilation are measured from.
    double reference_x() const { return reference_x_; }
    double reference_z() const { return reference_z_; }
    void set_reference() { reference_x_ = wall_.x; reference_z_ = wall_.z; }
    void set_reference(double x, double z) { reference_x_ = x; reference_z_ = z; }

    void set_loads(const Loads& loads) { loads_ = loads; }
    void hold_top_wall(bool held);
    // Rebuilds the neighbour list now (after grain sizes were changed).
    void rebuild_neighbours();
    // Viscous damping -rate·m·v on interior grains and the top wall (preparation only).
    void set_damping(double rate) {
        complete_step();
        damping_rate_ = rate;
    }
    void set_coupling(std::unique_ptr<Coupling> coupling);
    // Threads of the step, the caller's included (1 to ThreadPool::kMaxThreads;
    // the scene's integration.threads, else 1). Any count gives the same bits.
    void set_threads(int threads);
    int threads() const { return pool_->size(); }
    ThreadPool& pool() const { return *pool_; }
    // Overwrites grain velocities (tests and preparation).
    Grains& mutable_grains() {
        complete_step();
        return grains_;
    }
    TopWall& mutable_top_wall() { return wall_; }
    void set_clock(long step, double time) { step_ = step; time_ = time; }
    NeighbourList& mutable_neighbours() {
        complete_step();
        return list_;
    }

    // FNV-1a hash of the complete dynamic state (bit-exact comparisons).
    std::uint64_t state_hash() const;

private:
    void kick_wall(double half_dt);
    void drift_wall();
    void kick_interior(int begin, int end, double half_dt);
    void finish_interior(int begin, int end);
    // finish_interior without its half-kick, which start_interior then does.
    void finish_interior_forces(int begin, int end);
    // Runs the last step's put-off loop if it is still to run (see step()).
    void complete_step() const;
    // Grains [begin, end): the half-kick(s) and drift of step() with the
    // skin guard's count and the rebuild check's displacement, in one pass
    // (start_step_columns).
    StepStart start_interior(int begin, int end, bool tail, double skin_speed);
    void damp_interior(int begin, int end);
    double largest_displacement_squared(int begin, int end) const;
    template <class Body>
    void on_interior_ranges(Body&& body);
    std::string describe_motion_beyond_skin() const;
    void place_top_wall_grains();
    // The fluid model's own state (Coupling::saved_state), nullptr if none.
    const FluidState* fluid_state() const { return coupling_ ? coupling_->saved_state() : nullptr; }
    void sum_top_wall_forces();

    Scene scene_;
    ContactLaw law_;
    Grains grains_;
    TopWall wall_;
    NeighbourList list_;
    NeighbourBuilder builder_;
    Loads loads_;
    double box_length_;
    double dt_;
    long step_ = 0;
    double time_ = 0.0;
    double damping_rate_ = 0.0;
    double reference_x_ = 0.0, reference_z_ = 0.0;
    StageTimer timer_;
    std::unique_ptr<ThreadPool> pool_;
    // On the heap, where it always was: held inline it moves the addresses
    // of everything the allocator hands out after it, and the one-thread
    // contact pass of dry-4k measured 7 % slower so (the same work, other
    // cache conflicts: docs/performance.md, "The wet step in two loops, and
    // where the step's arrays lie").
    std::unique_ptr<ContactScratch> contact_scratch_ = std::make_unique<ContactScratch>();
    // The last step's interior grains still lack their put-off contact sums,
    // their coupling's forces and their second half-kick: the next step's
    // first loop, or complete_step() when anything reads or changes the
    // state first, does them.
    mutable bool tail_pending_ = false;
    BalancedSplit interior_split_;  // the ranges of on_interior_ranges
    std::vector<double> part_max_;  // per-range largest displacement (rebuild check)
    std::unique_ptr<Coupling> coupling_;
};

}  // namespace gouge
