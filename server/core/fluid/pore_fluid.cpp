#include "core/fluid/pore_fluid.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gouge {

namespace {
// The layer cannot be thinner than this for the grid (a collapsed or opened
// layer must not divide by zero).
constexpr double kMinHeight = 0.5;

double layer_height(const FluidGrid& grid, const TopWall& wall) {
    return std::max(kMinHeight, top_face_z(wall) - grid.z0);
}
}  // namespace

// −V/(1 − phi)·grad P at each interior grain, from its cell's row of the table
// (gradient of the bilinear interpolant of P, bilinear phi): added to the
// grain's force out[q], or (Hold) stored as out[q], held for the steps up to
// the next fluid step. Two forms rather than both at once: with one use of
// each product GCC contracts the update into a fused multiply-add, and the
// unsplit scheme (n_f = 1) keeps its arithmetic. Free functions on raw
// columns so that GCC vectorises them (gathers from the table).
template <bool Hold>
void PoreFluid::grain_force_columns(int n, const Cell* __restrict cells, const int* __restrict cell,
                                    const double* __restrict fx, const double* __restrict fz,
                                    const double* __restrict volume, double* __restrict out_x,
                                    double* __restrict out_z) {
    for (int q = 0; q < n; ++q) {
        const Cell& c = cells[cell[q]];
        const double sx = fx[q], sz = fz[q];
        const double w00 = (1 - sx) * (1 - sz), w10 = sx * (1 - sz), w01 = (1 - sx) * sz, w11 = sx * sz;
        const double ex = w00 * c.ex00 + w10 * c.ex10 + w01 * c.ex01 + w11 * c.ex11;
        const double ez = w00 * c.ez00 + w10 * c.ez10 + w01 * c.ez01 + w11 * c.ez11;
        if (Hold) {
            out_x[q] = volume[q] * ex;
            out_z[q] = volume[q] * ez;
        } else {
            out_x[q] += volume[q] * ex;
            out_z[q] += volume[q] * ez;
        }
    }
}

namespace {
// Adds the forces kept by grain id to the grains in their present order.
void add_by_id(int n, const std::int32_t* __restrict id, const double* __restrict held_fx,
               const double* __restrict held_fz, double* __restrict gfx, double* __restrict gfz) {
    for (int q = 0; q < n; ++q) {
        gfx[q] += held_fx[id[q]];
        gfz[q] += held_fz[id[q]];
    }
}

// The same additions from forces kept in the grains' present order.
void add_in_order(int n, const double* __restrict held_fx, const double* __restrict held_fz,
                  double* __restrict gfx, double* __restrict gfz) {
    for (int q = 0; q < n; ++q) {
        gfx[q] += held_fx[q];
        gfz[q] += held_fz[q];
    }
}
}  // namespace

PoreFluid::PoreFluid(const Scene& scene, const Grains& grains, const TopWall& wall,
                     double box_length, const FluidState& restored)
    : spec_(*scene.fluid),
      law_(find_permeability_law(scene.fluid->permeability)),
      scheme_(scene.fluid->solver == "explicit" ? FluidScheme::explicit_euler
                                                : FluidScheme::implicit) {
    if (!law_) throw std::invalid_argument("unknown permeability law " + spec_.permeability);
    solver_.set_increment_tolerance(spec_.tolerance);
    const double z0 = bottom_face_z(grains);
    grid_ = FluidGrid::build(box_length, z0, std::max(kMinHeight, top_face_z(wall) - z0),
                             spec_.spacing, spec_.layout());
    if (!restored.empty()) {
        // The grid shape is part of the state: the layer may have dilated since it was built.
        grid_.nx = restored.nx;
        grid_.nz = restored.nz;
        if (static_cast<int>(restored.pressure.size()) != grid_.size() ||
            restored.porosity.size() != restored.pressure.size() ||
            restored.porosity_2d.size() != restored.pressure.size())
            throw std::invalid_argument("restored fluid state does not match its grid shape");
        if (restored.grain_fx.size() != restored.grain_fz.size() ||
            (!restored.grain_fx.empty() && static_cast<int>(restored.grain_fx.size()) != grains.size()))
            throw std::invalid_argument("restored fluid state's held grain forces do not match the grains");
        state_ = restored;
        grid_.height = restored.height;
        update_coefficients(wall);
        if (spec_.compact()) {
            // The faces' solids are not state. Taken here so that the table is
            // whole; the next fluid step takes them again before any force
            // uses them (compact_coupling.h).
            locate_grains(grid_, grains, stencils_, pool_, spec_.compact());
            compact_deposit(grid_, grains, wall, stencils_, faces_deposit_, deposit_.q);
        }
        build_cell_table();
    } else {
        reset(grains, wall, spec_.p_initial);
    }
}

void PoreFluid::use_pool(ThreadPool* pool) {
    pool_ = pool;
    solver_.use_pool(pool);
}

void PoreFluid::reset(const Grains& grains, const TopWall& wall, double p) {
    const double z0 = bottom_face_z(grains);
    grid_ = FluidGrid::build(grid_.length, z0, std::max(kMinHeight, top_face_z(wall) - z0),
                             spec_.spacing, spec_.layout());
    locate_grains(grid_, grains, stencils_, pool_, spec_.compact());
    deposit(grains, wall);
    state_.grain_fx.clear();  // the next step pushes afresh
    state_.grain_fz.clear();
    held_id_.clear();
    held_filed_ = true;
    state_.nx = grid_.nx;
    state_.nz = grid_.nz;
    state_.height = grid_.height;
    state_.pressure.assign(grid_.size(), p);
    state_.porosity = deposit_.phi;
    state_.porosity_2d = deposit_.phi2;
    update_coefficients(wall);
    build_cell_table();
}

// The grains on the grid: porosities on the nodes, and the solids'
// divergence q in the coupling's form (central from the nodes, or compact
// from the faces, whose solids the forces then use).
void PoreFluid::deposit(const Grains& grains, const TopWall& wall) {
    deposit_grains(grid_, grains, wall, stencils_, deposit_, !spec_.compact());
    if (spec_.compact()) compact_deposit(grid_, grains, wall, stencils_, faces_deposit_, deposit_.q);
}

// Storage and permeability from the node porosities (the stretching source is
// set in advance(), where the old pressure is at hand).
void PoreFluid::update_coefficients(const TopWall&) {
    const int n = grid_.size();
    coefficients_.eta = spec_.eta;
    coefficients_.storage.resize(n);
    coefficients_.k.resize(n);
    for (int j = 0; j < grid_.nz; ++j) {
        const double area = grid_.node_area(j);
        for (int i = 0; i < grid_.nx; ++i) {
            const int k = grid_.index(i, j);
            coefficients_.storage[k] = area * spec_.beta * state_.porosity[k];
            coefficients_.k[k] = law_->k(state_.porosity[k], state_.porosity_2d[k], spec_.k_c);
        }
    }
    if (spec_.grain_drag) {
        node_drag_.resize(n);
        const bool single_grain = spec_.grain_drag_law == "single_grain";
        for (int k = 0; k < n; ++k) {
            const double phi = state_.porosity[k];
            const double per_grain_volume = single_grain ? spec_.eta / coefficients_.k[k]
                                                         : spec_.eta * phi * phi / (coefficients_.k[k] * (1.0 - phi));
            node_drag_[k] = spec_.grain_drag_factor * per_grain_volume;
        }
    }
}

void PoreFluid::advance(const Grains& grains, const TopWall& wall, double p_bottom,
                        double dt_fluid) {
    grid_.height = layer_height(grid_, wall);  // the rows stretch with the top wall
    state_.height = grid_.height;
    locate_grains(grid_, grains, stencils_, pool_, spec_.compact());
    stencils_fresh_ = true;  // the grains do not move before apply
    deposit(grains, wall);
    state_.porosity = deposit_.phi;
    state_.porosity_2d = deposit_.phi2;
    update_coefficients(wall);
    coefficients_.q = deposit_.q;
    // Nodes move with the grid at w_j = (z_j/h)·v_top: the Eulerian rate is
    // dP_j/dt − w_j·dP/dz, so c_j·w_j·dP/dz joins the right-hand side (lagged).
    const int n = grid_.size();
    coefficients_.s.assign(n, 0.0);
    const double v_top = wall.held ? 0.0 : wall.vz;
    const auto& p = state_.pressure;
    for (int j = 1; j + 1 < grid_.nz; ++j) {
        // (Wall rows: written as before the cell grid, whose bits they keep.)
        const double w = grid_.cells() ? v_top * grid_.row_z(j) / grid_.height : v_top * j / (grid_.nz - 1);
        const double span = grid_.cells() ? grid_.row_z(j + 1) - grid_.row_z(j - 1) : 2 * grid_.dz();
        for (int i = 0; i < grid_.nx; ++i) {
            const int k = grid_.index(i, j);
            coefficients_.s[k] = coefficients_.storage[k] * w * (p[k + grid_.nx] - p[k - grid_.nx]) / span;
        }
    }
    solver_.step(grid_, coefficients_, scheme_, bottom_drained_, p_bottom, dt_fluid,
                 state_.pressure);
    ++fluid_steps_;
    build_cell_table();
}

// The force on the grains is the transpose of what their velocities do to
// the fluid, so that the coupling exchanges energy without making any: the
// fluid's power on the solid, Σ_m P_m q_m (q the finite-volume divergence of
// deposit_grains), is Σ_m c_m·u_m with c_m the central P difference at node
// m times its half-width, and u_m = Σ_i w_im V_i u_i / S_m the node's
// volume-weighted solid velocity, S_m = A_m (1 − φ_m). Hence the force on
// grain i is V_i Σ_m w_im c_m / S_m: −V_i/(1 − φ)·∇P interpolated from the
// nodes. (The gradient of the bilinear interpolant of P, which this replaced,
// is not that transpose: at low permeability, where little diffusion damps
// the mismatch, it pumped energy into a layer at rest.) The normal velocity
// of the boundary rows is the walls' (deposit_grains), so grains feel no z
// force from those rows; the top wall feels it instead (add_forces).
void PoreFluid::build_cell_table() {
    if (spec_.compact()) return compact_gradients(grid_, state_.pressure, faces_deposit_, faces_);
    const auto& p = state_.pressure;
    const auto& phi = state_.porosity;
    const int nx = grid_.nx, nz = grid_.nz;
    std::vector<double>& ex = node_ex_;
    std::vector<double>& ez = node_ez_;
    ex.resize(grid_.size());
    ez.resize(grid_.size());
    const double dx = grid_.dx();
    for (int j = 0; j < nz; ++j) {
        const double hj = grid_.row_height(j);
        for (int i = 0; i < nx; ++i) {
            const int k = grid_.index(i, j);
            const double solid = grid_.node_area(j) * (1.0 - phi[k]);
            const int right = grid_.index(i + 1 == nx ? 0 : i + 1, j);
            const int left = grid_.index(i == 0 ? nx - 1 : i - 1, j);
            ex[k] = nx > 1 ? 0.5 * hj * (p[left] - p[right]) / solid : 0.0;
            ez[k] = (j > 0 && j + 1 < nz) ? 0.5 * dx * (p[k - nx] - p[k + nx]) / solid : 0.0;
        }
    }
    cells_.resize(static_cast<std::size_t>(nx) * (nz - 1));
    for (int j = 0; j + 1 < nz; ++j)
        for (int i = 0; i < nx; ++i) {
            const int k00 = grid_.index(i, j), k10 = grid_.index(i + 1 == nx ? 0 : i + 1, j);
            const int k01 = k00 + nx, k11 = k10 + nx;
            cells_[k00] = {ex[k00], ex[k10], ex[k01], ex[k11], ez[k00], ez[k10], ez[k01], ez[k11]};
        }
}

void PoreFluid::prepare(const Grains& grains, const TopWall& wall, const Loads& loads, double dt, long step) {
    if (step % spec_.n_f != 0) return;
    // Beside the contact pass the pool is busy: the fluid step's own loops
    // run on this thread. They would split only above 2048 nodes or 8192
    // grains per thread; measured on a 4k layer with a 1 d̄ grid (about 4000
    // nodes), the step still runs 1.10× faster with the fluid step beside
    // the contacts than after them with its loops split (docs/performance.md).
    ThreadPool* const pool = pool_;
    pool_ = nullptr;
    solver_.use_pool(nullptr);
    struct Restore {
        PoreFluid& f;
        ThreadPool* pool;
        ~Restore() {
            f.pool_ = pool;
            f.solver_.use_pool(pool);
        }
    } restore{*this, pool};
    advance(grains, wall, loads.p_inj, spec_.n_f * dt);
    prepared_step_ = step;
}

void PoreFluid::apply(Grains& grains, TopWall& wall, const Loads& loads, double, double dt, long step) {
    const bool fluid_step = step % spec_.n_f == 0;
    if (fluid_step) {
        if (prepared_step_ != step) advance(grains, wall, loads.p_inj, spec_.n_f * dt);
        prepared_step_ = -1;  // used: a later call for this step number advances afresh
        ready_fresh(grains, wall);
    } else if (held_filed_ && state_.grain_fx.empty()) {
        ready_fresh(grains, wall);  // a fresh or restarted fluid: push at once
    } else {
        ready_held(grains);
    }
    ready_drag(grains, wall, dt, fluid_step);
}

// The grains' drag reads this step's velocities, so it is taken at every
// step, sub-cycled or not: between fluid steps the faces' solid is deposited
// again (the held pressure forces no longer need the fluid step's). Held
// with the pressure forces over the fluid step instead, it missed the
// consolidation test by 0.01 more (docs/fluid.md).
void PoreFluid::ready_drag(const Grains& grains, TopWall& wall, double dt, bool fluid_step) {
    drag_ready_ = spec_.grain_drag && dt > 0;
    if (!drag_ready_) return;
    if (!fluid_step) {
        locate_grains(grid_, grains, stencils_, pool_, spec_.compact());
        compact_face_sums(grid_, grains, wall, stencils_, faces_deposit_);
    }
    const double on_top_wall =
        grain_drag_.apply(grid_, faces_deposit_, stencils_, node_drag_, grains, dt, drag_fx_, drag_fz_);
    // The pressure's part is the held pressure's (state, so a restored run
    // takes the same), the drag's the grains' at the top wall this step.
    wall.fluid_fz = compact_wall_force(grid_, state_.pressure) + on_top_wall;
}

// The pressure forces on grains [begin, end) at their located stencils, in
// the coupling's form, into out_x/out_z indexed by grain (added, or stored
// to be held: grain_force_columns says why the two differ).
template <bool Hold>
void PoreFluid::grain_forces(int b, int e, double* out_x, double* out_z) const {
    if (spec_.compact())
        compact_grain_forces<Hold>(faces_, stencils_, b, e, out_x, out_z);
    else
        grain_force_columns<Hold>(e - b, cells_.data(), stencils_.k00.data() + b, stencils_.fx.data() + b,
                                  stencils_.fz.data() + b, stencils_.volume.data() + b, out_x + b, out_z + b);
}

void PoreFluid::add_forces(Grains& g, TopWall& wall) {
    ready_fresh(g, wall);
    drag_ready_ = false;  // pushed at once, between steps: no step to relax a velocity over
    add_grain_forces(g, 0, g.n_interior);
}

void PoreFluid::ready_fresh(const Grains& g, TopWall& wall) {
    if (!stencils_fresh_) locate_grains(grid_, g, stencils_, pool_, spec_.compact());
    stencils_fresh_ = false;  // the grains move before the next fluid step
    if (spec_.n_f == 1) {     // every step is a fluid step: nothing to hold
        state_.grain_fx.clear();
        state_.grain_fz.clear();
        held_id_.clear();
        held_filed_ = true;
        ready_ = Ready::fresh;
    } else {
        // Computed here rather than where they are added, so that the held
        // forces are whole (and may be filed) from now on, whatever reads them.
        const int n = g.n_interior;
        held_fx_.resize(n);
        held_fz_.resize(n);
        held_id_.resize(n);
        auto hold = [&](int b, int e) {
            grain_forces<true>(b, e, held_fx_.data(), held_fz_.data());
            std::copy(g.id.begin() + b, g.id.begin() + e, held_id_.begin() + b);
        };
        parallel_ranges_or_serial(pool_, n, hold);
        held_resorts_ = g.resorts;
        held_table_size_ = g.size();
        held_filed_ = false;
        ready_ = Ready::held_in_order;
    }
    if (spec_.compact()) {
        wall.fluid_fz = compact_wall_force(grid_, state_.pressure);  // v_top enters the top face only
        return;
    }
    // The wall's share of the transpose (build_cell_table): v_top enters the
    // divergence of the top row and of the row below it by half each, so the
    // wall feels the mean P of the top half-cell over l × d̄ of depth. With no
    // flow through the wall ∂P/∂z = 0 there, and this is the face's P to
    // second order in the spacing.
    const auto& p = state_.pressure;
    const int top_row = grid_.nz - 1;
    double top = 0.0;
    for (int i = 0; i < grid_.nx; ++i)
        top += 0.5 * (p[grid_.index(i, top_row)] + p[grid_.index(i, top_row - 1)]);
    wall.fluid_fz = top * grid_.dx();
}

// Between fluid steps the forces of the last one, in the order it left them
// while no neighbour build has re-sorted the grains since, else by id.
void PoreFluid::ready_held(const Grains& g) {
    if (static_cast<int>(held_id_.size()) == g.n_interior && g.resorts == held_resorts_) {
        ready_ = Ready::held_in_order;
    } else {
        file_held_forces();
        ready_ = Ready::held_by_id;
    }
}

// Fresh forces straight onto the grains (n_f = 1); held ones as every held
// step adds them, from the grains' order or by id (the same numbers).
void PoreFluid::add_grain_forces(Grains& g, int b, int e) {
    if (b >= e) return;
    switch (ready_) {
    case Ready::fresh:
        grain_forces<false>(b, e, g.fx.data(), g.fz.data());
        break;
    case Ready::held_in_order:
        add_in_order(e - b, held_fx_.data() + b, held_fz_.data() + b, g.fx.data() + b, g.fz.data() + b);
        break;
    case Ready::held_by_id:
        add_by_id(e - b, g.id.data() + b, state_.grain_fx.data(), state_.grain_fz.data(), g.fx.data() + b,
                  g.fz.data() + b);
        break;
    }
    if (drag_ready_) add_in_order(e - b, drag_fx_.data() + b, drag_fz_.data() + b, g.fx.data() + b, g.fz.data() + b);
}

// Ids run over 0 .. size−1 (Grains::add); wall grains' entries stay 0.
void PoreFluid::file_held_forces() const {
    if (held_filed_) return;
    state_.grain_fx.assign(held_table_size_, 0.0);
    state_.grain_fz.assign(held_table_size_, 0.0);
    for (std::size_t q = 0; q < held_id_.size(); ++q) {
        state_.grain_fx[held_id_[q]] = held_fx_[q];
        state_.grain_fz[held_id_[q]] = held_fz_[q];
    }
    held_filed_ = true;
}

double PoreFluid::explicit_limit() const {
    return FluidSolver::explicit_limit(grid_, coefficients_, bottom_drained_);
}

FluidReadings observe_fluid(const PoreFluid& f) {
    const FluidGrid& g = f.grid();
    const FluidState& s = f.state();
    const auto& k = f.permeability();
    FluidReadings o;
    double area_sum = 0, p_sum = 0, phi_sum = 0, resistance = 0;
    o.row_z.resize(g.nz);
    o.row_pressure.resize(g.nz);
    for (int j = 0; j < g.nz; ++j) {
        double row_p = 0, row_k = 0;
        for (int i = 0; i < g.nx; ++i) {
            const int n = g.index(i, j);
            row_p += s.pressure[n];
            row_k += k[n];
            area_sum += g.node_area(j);
            p_sum += g.node_area(j) * s.pressure[n];
            phi_sum += g.node_area(j) * s.porosity[n];
            o.clamped_porosity_nodes += porosity_clamped(s.porosity[n], s.porosity_2d[n]);
        }
        o.row_z[j] = g.row_z(j);
        o.row_pressure[j] = row_p / g.nx;
        resistance += (g.row_height(j) / g.height) / (row_k / g.nx);
    }
    o.mean_pressure = p_sum / area_sum;
    o.top_pressure = o.row_pressure.back();
    o.bottom_flux = f.bottom_drained() ? f.last_budget().bottom_inflow / g.length : 0.0;
    const double k_eff = 1.0 / resistance;
    const double phi_mean = phi_sum / area_sum;
    o.diffusivity = k_eff / (f.spec().eta * f.spec().beta * phi_mean);
    o.diffusion_time = 4.0 * g.height * g.height / (M_PI * M_PI * o.diffusivity);
    return o;
}

FluidReadings PoreFluid::read(const TopWall&, const Loads&) const { return observe_fluid(*this); }

std::optional<PressureField> PoreFluid::pressure_field() const {
    PressureField f;
    f.nx = grid_.nx, f.nz = grid_.nz;
    f.dx = grid_.dx(), f.dz = grid_.dz(), f.z0 = grid_.z0;
    for (int j = 0; j < grid_.nz; ++j) f.row_z.push_back(grid_.row_z(j));
    f.pressure = state_.pressure;
    f.porosity = state_.porosity;
    f.permeability = coefficients_.k;
    return f;
}

std::optional<SolverWork> PoreFluid::solver_work() const {
    return SolverWork{spec_.n_f, fluid_steps_, solver_.iterative_solves(), solver_.sweeps(),
                      solver_.factorisations()};
}

std::optional<double> PoreFluid::explicit_step_limit() const {
    if (spec_.solver != "explicit") return std::nullopt;
    return explicit_limit();
}

}  // namespace gouge
