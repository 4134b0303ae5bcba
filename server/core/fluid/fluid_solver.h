#pragma once
// One time step of the excess pore pressure on a FluidGrid (docs/fluid.md):
//
//   c_j·(P_j' − P_j)/dt = Σ_faces T_f·(P_nb' − P_j') − q_j + s_j
//
// with c_j = A_j·beta·phi_j (storage of node j's control area A_j), T_f the face
// transmissibilities k_f·(face length)/(node distance)/eta, q_j = ∫div(u_s) dA and
// s_j the grid-stretching source. Implicit (backward Euler, P' on the right) or
// explicit (P on the right). The bottom row is either held at P_inj (drained)
// or sealed (no flow); the top row is always sealed; x is periodic. On a cell
// grid (fluid_grid.h) row 0 is the wall face: the reservoir's pressure, half
// a cell below the first cell's centre.
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <utility>
#include <vector>

#include "core/fluid/fluid_grid.h"
#include "core/parallel/thread_pool.h"

namespace gouge {

enum class FluidScheme { implicit, explicit_euler };

struct FluidCoefficients {
    std::vector<double> storage;  // c_j = A_j·beta·phi_j [d̄²/E]
    std::vector<double> k;        // node permeability [d̄²]
    std::vector<double> q;        // ∫div(u_s) dA [d̄²/t0]
    std::vector<double> s;        // stretching source [d̄²/t0]
    double eta = 1.0;             // viscosity [E·t0]
};

// What one step did, in integrated form (all [d̄²/t0] per d̄ of depth).
struct FluidBudget {
    double storage_rate = 0;   // Σ c_j·(P_j' − P_j)/dt over the unknown nodes
    double stretching = 0;     // Σ s_j
    double solid_source = 0;   // Σ q_j over the unknown nodes
    double bottom_inflow = 0;  // Darcy flow from the reservoir through the bottom face
    // Σ of the absolute values of every node's terms: the scale of the sums'
    // rounding error, which can dwarf the sums themselves when they cancel.
    double magnitude = 0;
};

class FluidSolver {
  public:
    // Advances `pressure` (all grid nodes) by dt. Throws std::runtime_error if the
    // explicit scheme is asked for a step above its stability limit.
    void step(const FluidGrid& grid, const FluidCoefficients& c, FluidScheme scheme,
              bool bottom_drained, double p_bottom, double dt, std::vector<double>& pressure);

    // Largest stable explicit step for these coefficients: min_j c_j/Σ_f T_f.
    static double explicit_limit(const FluidGrid& grid, const FluidCoefficients& c,
                                 bool bottom_drained);

    const FluidBudget& budget() const { return budget_; }
    long factorisations() const { return factorisations_; }
    // Steps solved matrix-free (Jacobi or conjugate gradients), and their
    // iterations in all (sweeps or CG iterations).
    long iterative_solves() const { return iterative_solves_; }
    long sweeps() const { return sweeps_; }
    // Threads for the elementwise loops and max reductions of the sweeps and
    // conjugate gradients (the inner products stay in one fixed order).
    void use_pool(ThreadPool* pool) { pool_ = pool; }
    // Relative error bound at which the matrix-free solves stop (fluid.tolerance).
    void set_increment_tolerance(double tolerance) { increment_tolerance_ = tolerance; }
    // Tests: always use the direct solver.
    void set_direct_only(bool direct) { direct_only_ = direct; }
    long pattern_analyses() const { return analyses_; }

  private:
    void build_transmissibilities(const FluidGrid& grid, const FluidCoefficients& c, bool drained);
    // Row 0 is not an unknown: the reservoir's when the bottom drains, and
    // always on a cell grid (it owns no fluid).
    static bool held_bottom_row(const FluidGrid& g, bool drained) { return drained || g.cells(); }
    void ensure_pattern(const FluidGrid& grid, bool bottom_drained);
    void conserve_mass(const FluidGrid& g, const FluidCoefficients& c, bool drained, double p_bottom,
                       double dt, const double* old, double* increment) const;
    bool relax_implicit(const FluidGrid& grid, const FluidCoefficients& c, bool drained,
                        double p_bottom, double dt, std::vector<double>& p);
    int jacobi_sweeps(int nx, int first, int n, double rho, double tolerance, double*& increment);
    int conjugate_gradients(int nx, int first, int n, double rho, double tolerance, double*& increment);
    double periodic_sum(int nx, int k, int row, const double* v) const;
    double periodic_flow(int nx, int k, int row, const double* v) const;
    void solve_direct(const FluidGrid& grid, const FluidCoefficients& c, bool drained,
                      double p_bottom, double dt, std::vector<double>& p);

    // The nodes per thread below which a loop runs on one thread: the loops
    // over nodes do a few operations per node, less than a parallel loop
    // costs on a grid of a 4k layer (about 1000 nodes).
    static constexpr int kMinNodesPerPart = 2048;
    template <class Body>
    void ranges(int n, Body&& body) const {
        parallel_ranges_or_serial(pool_, n, body, kMinNodesPerPart);
    }
    // max over [0, n) of part(begin, end), each part a max over its range.
    template <class Part>
    double parallel_max(int n, Part&& part) const;

    ThreadPool* pool_ = nullptr;
    mutable std::vector<double> part_max_;
    // Face transmissibilities: tx[k] to the right neighbour, tz[k] to the node
    // above; txl[k] = tx[left of k], tzd[k] = tz[below k] (0 on row 0).
    std::vector<double> tx_, tz_, txl_, tzd_;
    // Matrix of the unknowns (rows j_first..nz−1), its pattern fixed per grid shape.
    Eigen::SparseMatrix<double> matrix_;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
    // Strongly diagonally dominant systems (storage/dt ≫ transmissibilities, the
    // usual case at DEM time steps) converge in a few Jacobi sweeps for the
    // increment, far cheaper than a refactorisation: d_k = b_k + Σ a·d_nb
    // (east, west, north, south); the padded old pressure and two iterates.
    std::vector<double> b_, ae_, aw_, an_, as_, padded_old_, iterate_, next_;
    // Conjugate gradients: the diagonal c_k/dt + Σ_f T_f, the preconditioned
    // residual, the search direction and the matrix applied to it (padded).
    std::vector<double> diagonal_, residual_, direction_, product_;
    std::vector<std::pair<double, double>> row_ends_;  // b at each row's two ends
    std::vector<int> diag_, right_, up_;               // value offsets of each unknown's entries
    int pattern_nx_ = -1, pattern_nz_ = -1;
    bool pattern_drained_ = false;
    Eigen::VectorXd rhs_, solution_;
    std::vector<double> old_;
    FluidBudget budget_;
    double increment_tolerance_ = 1e-5;
    long factorisations_ = 0, analyses_ = 0, iterative_solves_ = 0, sweeps_ = 0;
    bool direct_only_ = false;
};

}  // namespace gouge
