#pragma once
// The pore fluid of a wet scene (SPEC §4): a Coupling that, every n_f DEM
// steps, maps the grains onto the FluidGrid, advances the excess pore pressure
// and pushes back on the grains (−V_i/(1−phi)·grad P at each centre) and on the
// top wall (P at its face × l × d̄). Between two fluid steps both the pressure
// and these forces are held: the two phases exchange every n_f steps.
// docs/fluid.md has the scheme. A dry world never constructs one.
#include <cstdint>
#include <vector>

#include "core/fluid/compact_coupling.h"
#include "core/fluid/compact_drag.h"
#include "core/fluid/fluid_grid.h"
#include "core/fluid/fluid_solver.h"
#include "core/fluid/fluid_state.h"
#include "core/fluid/permeability.h"
#include "core/scene/scene.h"
#include "core/fluid/coupling.h"

namespace gouge {

class PoreFluid : public Coupling {
  public:
    // A fluid for the layer `grains`/`wall`; continues from `restored` when that
    // holds a state, else starts at the scene's uniform p_initial.
    PoreFluid(const Scene& scene, const Grains& grains, const TopWall& wall, double box_length,
              const FluidState& restored = FluidState{});

    void use_pool(ThreadPool* pool) override;
    // The fluid step, on a step that has one (step % n_f == 0), on the
    // calling thread alone.
    void prepare(const Grains& grains, const TopWall& wall, const Loads& loads, double dt, long step) override;
    // On a fluid step the new pressure's forces at the grains' present
    // positions, between two the held ones (by grain id once the grains
    // were re-sorted), made ready; and the wall's force.
    void apply(Grains& grains, TopWall& wall, const Loads& loads, double box_length, double dt,
               long step) override;
    void add_grain_forces(Grains& grains, int begin, int end) override;

    // One fluid step of length dt_fluid with the reservoir at p_bottom.
    void advance(const Grains& grains, const TopWall& wall, double p_bottom, double dt_fluid);
    // Adds the pressure-gradient forces of the current pressure at the grains'
    // current positions to the interior grains (when the fluid is sub-cycled,
    // holding them for the steps up to the next fluid step), and sets
    // wall.fluid_fz: apply() and add_grain_forces() of a fluid step at once.
    void add_forces(Grains& grains, TopWall& wall);
    void push_at_once(Grains& grains, TopWall& wall, const Loads&, double) override { add_forces(grains, wall); }
    // Uniform pressure p on a grid rebuilt for the current layer (start of an experiment).
    void reset(const Grains& grains, const TopWall& wall, double p) override;
    const FluidState* saved_state() const override { return &state(); }
    // observe_fluid's figures (below).
    FluidReadings read(const TopWall&, const Loads&) const override;
    std::optional<PressureField> pressure_field() const override;
    std::optional<SolverWork> solver_work() const override;
    // explicit_limit(), where the scene asked for the explicit solver.
    std::optional<double> explicit_step_limit() const override;

    // Sealing the bottom too (no flow through either wall) isolates the layer:
    // undrained and conservation checks. Not a scene option.
    void set_bottom_sealed(bool sealed) { bottom_drained_ = !sealed; }
    bool bottom_drained() const { return bottom_drained_; }

    // Its held forces by grain id as the last fluid step computed them.
    const FluidState& state() const {
        file_held_forces();
        return state_;
    }
    const FluidGrid& grid() const { return grid_; }
    const FluidSpec& spec() const { return spec_; }
    const std::vector<double>& permeability() const { return coefficients_.k; }
    // fluid.grain_drag: its law's coefficient per node [E·t0/d̄²] (empty without it).
    const std::vector<double>& grain_drag_coefficients() const { return node_drag_; }
    const FluidBudget& last_budget() const { return solver_.budget(); }
    // The last fluid step's grain deposit (porosity, solid velocity, its divergence q).
    const GridDeposit& deposit() const { return deposit_; }
    const FluidSolver& solver() const { return solver_; }
    long fluid_steps() const { return fluid_steps_; }
    // Largest stable explicit fluid step for the current coefficients [t0].
    double explicit_limit() const;

  private:
    void deposit(const Grains& grains, const TopWall& wall);
    void update_coefficients(const TopWall& wall);
    void build_cell_table();

    // Per grid cell, what the force on a grain inside needs (one cache line):
    // the force per solid volume at its four corner nodes, −∇P/(1 − φ) in the
    // discrete form that is the transpose of the solid-velocity divergence
    // (build_cell_table says why).
    struct Cell {
        double ex00, ex10, ex01, ex11;
        double ez00, ez10, ez01, ez11;
    };

    template <bool Hold>
    static void grain_force_columns(int n, const Cell* __restrict cells, const int* __restrict cell,
                                    const double* __restrict fx, const double* __restrict fz,
                                    const double* __restrict volume, double* __restrict out_x,
                                    double* __restrict out_z);
    // What apply() made ready for add_grain_forces: the forces of a fluid
    // step, computed there and added (n_f = 1: nothing to hold), or the held
    // ones, kept in the grains' order (no re-sort since) or by id in state_.
    enum class Ready : std::uint8_t { fresh, held_in_order, held_by_id };
    template <bool Hold>
    void grain_forces(int begin, int end, double* out_x, double* out_z) const;
    void ready_fresh(const Grains& grains, TopWall& wall);
    void ready_held(const Grains& grains);
    void ready_drag(const Grains& grains, TopWall& wall, double dt, bool fluid_step);
    // Puts held_fx_ into state_ by grain id, if not done yet: only when read
    // (a saved state) or needed (a re-sort), since ids of a range of grains
    // are spread over the whole table and two threads filing them would
    // write the same cache lines: the filing is serial.
    void file_held_forces() const;

    ThreadPool* pool_ = nullptr;
    FluidSpec spec_;
    const PermeabilityLaw* law_;
    FluidScheme scheme_;
    bool bottom_drained_ = true;
    FluidGrid grid_;
    // Mutable for the held forces' filing by id, done when first read.
    mutable FluidState state_;
    GridDeposit deposit_;
    FluidCoefficients coefficients_;
    FluidSolver solver_;
    long fluid_steps_ = 0;
    GrainStencils stencils_;  // of the interior grains, when fresh
    bool stencils_fresh_ = false;
    std::vector<Cell> cells_;
    std::vector<double> node_ex_, node_ez_;  // build_cell_table's node values, kept between steps
    FaceDeposit faces_deposit_;              // the compact coupling's face solids,
    FaceGradients faces_;                    // and its gradients in place of cells_
    std::vector<double> node_drag_;          // fluid.grain_drag: its law's coefficient per node [E·t0/d̄²]
    // The held forces (fluid.n_f > 1) as the last fluid step computed them,
    // in the grains' order then, and that order (their ids and the grains'
    // count of re-sorts): state_ keeps them by id once filed. Empty after a
    // reset or a restore.
    std::vector<double> held_fx_, held_fz_;
    // fluid.grain_drag: this step's drag with its reaction, by grain.
    GrainDrag grain_drag_;
    std::vector<double> drag_fx_, drag_fz_;
    bool drag_ready_ = false;
    std::vector<std::int32_t> held_id_;
    std::uint64_t held_resorts_ = 0;
    int held_table_size_ = 0;           // the grains' count, walls' included (the table's length)
    mutable bool held_filed_ = true;    // state_'s table holds held_fx_
    Ready ready_ = Ready::fresh;
    long prepared_step_ = -1;  // the step whose fluid step prepare() took
};

// Fluid observables of SPEC §5, one definition used everywhere.

// k_eff is the series (harmonic) mean over rows of each row's mean k.
FluidReadings observe_fluid(const PoreFluid& fluid);

}  // namespace gouge
