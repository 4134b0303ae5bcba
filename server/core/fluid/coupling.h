#pragma once
// The interface a fluid model implements to take part in the step (World
// calls it; coupling_factory.h makes the one a scene asks for), and what it
// reports for the observables. A model lives in fluid/ and touches the rest
// of the core only through this: adding one is a class here and a line in
// the factory.
#include <optional>
#include <vector>

#include "core/fluid/fluid_state.h"
#include "core/grains/grains.h"
#include "core/grains/walls.h"
#include "core/parallel/thread_pool.h"
#include "core/scene/scene.h"

namespace gouge {

// The fluid's part of the observables (observe.h), the same fields for every
// model.
struct FluidReadings {
    double mean_pressure = 0;    // area-weighted excess pore pressure [E]
    double top_pressure = 0;     // at the top wall face [E]
    double bottom_flux = 0;      // Darcy flux into the layer through the bottom [d̄/t0]
    double diffusivity = 0;      // of the current state [d̄²/t0]
    double diffusion_time = 0;   // 4h²/(pi²·D) [t0]
    // Grid nodes whose 3D or 2D porosity was clamped to a bound of
    // permeability.h at the last deposit: there the law is evaluated at the
    // bound, not at the packing's value.
    int clamped_porosity_nodes = 0;
    // The depth profile of the pressure: row heights above the bottom face
    // [d̄] and row means [E]. One row is a uniform pressure; none, a model
    // whose depth profile is not reported (the drained one).
    std::vector<double> row_z, row_pressure;
};

// The pressure field of a model that keeps one on a grid (queries,
// snapshots): nx × nz nodes, rows from the bottom, and per node (row-major,
// row 0 first) the excess pressure [E], porosity and permeability [d̄²].
struct PressureField {
    int nx = 0, nz = 0;
    double dx = 0, dz = 0;  // node spacings [d̄]
    double z0 = 0;          // height of row 0 [d̄]
    std::vector<double> row_z, pressure, porosity, permeability;
};

// What a model's solver has done so far (benchmarks).
struct SolverWork {
    int n_f = 1;  // DEM steps per fluid step
    long fluid_steps = 0, iterative_solves = 0, sweeps = 0, factorisations = 0;
};

class Coupling {
public:
    virtual ~Coupling() = default;
    // The threads its loops may use (owned by the World, which outlives it).
    virtual void use_pool(ThreadPool* pool) = 0;
    // Puts the forces of the current state on the grains and the top wall at
    // once (a world built from a packing, before its first step).
    virtual void push_at_once(Grains& grains, TopWall& wall, const Loads& loads, double box_length) = 0;
    // Its own update for the step (the pore fluid's new pressure field),
    // where it reads only the grains' positions and velocities after the
    // drift and the top wall, never their forces: the step runs it on the
    // calling thread beside the contact pass, before apply(). It must not
    // use the pool. apply() does it if prepare() was not called.
    virtual void prepare(const Grains&, const TopWall&, const Loads&, double /*dt*/, long /*step*/) {}
    // Its part of the step once the contact pass has run: its own update if
    // prepare() did not take it, the force on the top wall (wall.fluid_fz), and the
    // interior grains' forces of the current state made ready for
    // add_grain_forces. On the calling thread; it may use the pool.
    virtual void apply(Grains& grains, TopWall& wall, const Loads& loads, double box_length, double dt,
                       long step) = 0;
    // Adds the forces apply() made ready to the interior grains [begin,
    // end), after their contact forces and before anything moves them: once
    // for each range of a split of the interior grains, ranges possibly on
    // several threads at once. The step does it in its next first loop
    // (World::complete_step), so a coupling that does not push on the
    // grains (the default) costs that loop nothing.
    virtual void add_grain_forces(Grains&, int /*begin*/, int /*end*/) {}
    // A uniform pressure p fitted to the layer as it is now (the start of an
    // experiment). Nothing to do for a model without a state of its own.
    virtual void reset(const Grains&, const TopWall&, double /*p*/) {}
    // Its evolving state, saved and hashed with the world's (nullptr: none).
    virtual const FluidState* saved_state() const { return nullptr; }
    // What the observables and depth profiles report of the fluid now.
    virtual FluidReadings read(const TopWall& wall, const Loads& loads) const = 0;
    // Its pressure field, for a model that keeps one on a grid.
    virtual std::optional<PressureField> pressure_field() const { return std::nullopt; }
    // Its solver's work so far, for a model that solves for its pressure.
    virtual std::optional<SolverWork> solver_work() const { return std::nullopt; }
    // The largest fluid step n_f·dt [t0] an explicit solver in force is stable
    // at in the current state; none where no explicit solver runs.
    virtual std::optional<double> explicit_step_limit() const { return std::nullopt; }
};


}  // namespace gouge
