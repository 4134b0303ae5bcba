#include "core/fluid/fluid_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/fluid/permeability.h"

namespace gouge {

namespace {
// Below this diagonal dominance the matrix-free path is used: each Jacobi
// sweep shrinks the error (max norm) at least by this factor.
constexpr double kIterativeDominance = 0.5;
// Stop when the error bound of the iterate is below the increment tolerance
// (fluid.tolerance, default 1e-5) of the step's pressure increment (the part
// the DEM forcing drives), but never ask for less than kRoundingTolerance·max|P|
// (the rounding of P itself). docs/fluid.md: why these values.
constexpr double kRoundingTolerance = 1e-16;
constexpr int kMaxSweeps = 60;
// Conjugate gradients beyond this count cost more than a refactorisation on
// the grids of the benchmark layers (about 150 sweeps' worth).
constexpr int kMaxConjugateIterations = 100;

// Free functions on raw columns (see integrate.h): GCC vectorises them.

// Harmonic-mean face transmissibilities t[k] = face_k(a[k], b[k])·scale.
void face_columns(int n, double scale, const double* __restrict a, const double* __restrict b,
                  double* __restrict t) {
    for (int k = 0; k < n; ++k) t[k] = face_permeability(a[k], b[k]) * scale;
}

// Jacobi form of node k's equation for the increment d = P' − P,
// d_k = b_k + Σ_f a_f·d_nb, without the old pressure's flows (added by
// add_flow_columns), and its dominance Σ_f a_f (the max over nodes is the
// max-norm contraction factor of a sweep).
void scaled_stencil_columns(int n, double inv_dt, const double* __restrict storage,
                            const double* __restrict q, const double* __restrict s,
                            const double* __restrict tx, const double* __restrict txl,
                            const double* __restrict tz, const double* __restrict tzd,
                            double* __restrict b, double* __restrict ae, double* __restrict aw,
                            double* __restrict an, double* __restrict as,
                            double* __restrict ratio, double* __restrict diagonal) {
    for (int k = 0; k < n; ++k) {
        const double t = tx[k] + txl[k] + tz[k] + tzd[k];
        const double c = storage[k] * inv_dt;
        diagonal[k] = c + t;
        const double inv = 1.0 / (c + t);
        b[k] = (s[k] - q[k]) * inv;
        ae[k] = tx[k] * inv;
        aw[k] = txl[k] * inv;
        an[k] = tz[k] * inv;
        as[k] = tzd[k] * inv;
        ratio[k] = t * inv;
    }
}

// b_k += Σ_f a_f·(P_nb − P_k): the flows of the old pressure. Differences
// first, so no term of the size of P is rounded. p is padded (p[-nx..n+nx)
// readable); the flat ±1 neighbours are wrong at the row ends, which the
// caller redoes.
void add_flow_columns(int n, int nx, const double* __restrict ae, const double* __restrict aw,
                      const double* __restrict an, const double* __restrict as,
                      const double* __restrict p, double* __restrict b) {
    for (int k = 0; k < n; ++k)
        b[k] += ae[k] * (p[k + 1] - p[k]) + aw[k] * (p[k - 1] - p[k]) + an[k] * (p[k + nx] - p[k]) +
                as[k] * (p[k - nx] - p[k]);
}

// One Jacobi sweep over n nodes from p (padded as above; the caller redoes
// the row ends).
void jacobi_columns(int n, int nx, const double* __restrict b, const double* __restrict ae,
                    const double* __restrict aw, const double* __restrict an,
                    const double* __restrict as, const double* __restrict p,
                    double* __restrict next) {
    for (int k = 0; k < n; ++k)
        next[k] =
            b[k] + ae[k] * p[k + 1] + aw[k] * p[k - 1] + an[k] * p[k + nx] + as[k] * p[k - nx];
}

// w = (I − J)·v over n nodes, J the Jacobi stencil (padded v; the caller
// redoes the row ends): the scaled system matrix applied to v.
void scaled_matrix_columns(int n, int nx, const double* __restrict ae, const double* __restrict aw,
                           const double* __restrict an, const double* __restrict as,
                           const double* __restrict v, double* __restrict w) {
    for (int k = 0; k < n; ++k)
        w[k] = v[k] - (ae[k] * v[k + 1] + aw[k] * v[k - 1] + an[k] * v[k + nx] + as[k] * v[k - nx]);
}

// Max reductions in eight independent lanes: a single running max is a chain
// of dependent instructions (GCC does not vectorise FP max reductions).
constexpr int kLanes = 8;

double max_abs_difference(int n, const double* __restrict a, const double* __restrict b) {
    double lane[kLanes] = {};
    int k = 0;
    for (; k + kLanes <= n; k += kLanes)
        for (int l = 0; l < kLanes; ++l) lane[l] = std::max(lane[l], std::abs(a[k + l] - b[k + l]));
    double m = 0.0;
    for (; k < n; ++k) m = std::max(m, std::abs(a[k] - b[k]));
    for (double v : lane) m = std::max(m, v);
    return m;
}

double max_abs(int n, const double* __restrict a) {
    double lane[kLanes] = {};
    int k = 0;
    for (; k + kLanes <= n; k += kLanes)
        for (int l = 0; l < kLanes; ++l) lane[l] = std::max(lane[l], std::abs(a[k + l]));
    double m = 0.0;
    for (; k < n; ++k) m = std::max(m, std::abs(a[k]));
    for (double v : lane) m = std::max(m, v);
    return m;
}
// Σ_k d_k·a_k·b_k: the inner products of preconditioned CG (d the diagonal).
double weighted_dot(int n, const double* __restrict d, const double* __restrict a,
                    const double* __restrict b) {
    double lane[kLanes] = {};
    int k = 0;
    for (; k + kLanes <= n; k += kLanes)
        for (int l = 0; l < kLanes; ++l) lane[l] += d[k + l] * a[k + l] * b[k + l];
    double sum = 0.0;
    for (; k < n; ++k) sum += d[k] * a[k] * b[k];
    for (double v : lane) sum += v;
    return sum;
}
}  // namespace

// A max does not depend on the order: any partition gives the same answer.
template <class Part>
double FluidSolver::parallel_max(int n, Part&& part) const {
    const int parts = pool_ ? range_count(*pool_, n, kMinNodesPerPart) : 1;
    if (parts == 1) return part(0, n);
    part_max_.assign(parts, 0.0);
    parallel_parts(*pool_, n, [&](int p, int b, int e) { part_max_[p] = part(b, e); }, kMinNodesPerPart);
    double m = 0.0;
    for (double v : part_max_) m = std::max(m, v);
    return m;
}

// tx[k]: to the right neighbour (periodic), tz[k]: to the node above; txl and
// tzd are the same faces seen from the other node (left, below), so the
// per-node loops need no index arithmetic.
// On a cell grid the face between row 0 (the reservoir, on the wall face) and
// the first cell is half a cell from its centre, and closed when the bottom is
// sealed.
void FluidSolver::build_transmissibilities(const FluidGrid& g, const FluidCoefficients& c, bool drained) {
    const int n = g.size(), nx = g.nx;
    tx_.assign(n, 0.0);
    tz_.assign(n, 0.0);
    txl_.resize(n);
    tzd_.resize(n);
    const double dx = g.dx(), dz = g.dz();
    const double* k = c.k.data();
    if (nx > 1) {  // x faces have the row's control height; with nx = 1 there is no x flow
        face_columns(n - 1, 1.0, k, k + 1, tx_.data());
        for (int j = 0; j < g.nz; ++j) {
            const int end = g.index(nx - 1, j);
            tx_[end] = face_permeability(k[end], k[g.index(0, j)]);
            const double scale = g.row_height(j) / dx / c.eta;
            for (int i = 0; i < nx; ++i) tx_[end - i] *= scale;
        }
    }
    face_columns(n - nx, dx / dz / c.eta, k, k + nx, tz_.data());
    for (int j = 0; j < g.nz; ++j) {
        const int row = g.index(0, j);
        txl_[row] = tx_[row + nx - 1];
        std::copy(tx_.begin() + row, tx_.begin() + row + nx - 1, txl_.begin() + row + 1);
    }
    if (g.cells()) {
        const double scale = drained ? g.dz() / g.gap_above(0) : 0.0;
        for (int i = 0; i < nx; ++i) tz_[i] *= scale;
    }
    std::fill(tzd_.begin(), tzd_.begin() + nx, 0.0);
    std::copy(tz_.begin(), tz_.end() - nx, tzd_.begin() + nx);
}

double FluidSolver::explicit_limit(const FluidGrid& g, const FluidCoefficients& c,
                                   bool bottom_drained) {
    FluidSolver scratch;
    scratch.build_transmissibilities(g, c, bottom_drained);
    double limit = std::numeric_limits<double>::infinity();
    for (int j = held_bottom_row(g, bottom_drained) ? 1 : 0; j < g.nz; ++j)
        for (int i = 0; i < g.nx; ++i) {
            const int k = g.index(i, j);
            const int left = g.index(i == 0 ? g.nx - 1 : i - 1, j);
            double sum = scratch.tx_[k] + scratch.tx_[left];
            if (j + 1 < g.nz) sum += scratch.tz_[k];
            if (j > 0) sum += scratch.tz_[k - g.nx];
            if (sum > 0) limit = std::min(limit, c.storage[k] / sum);
        }
    return limit;
}

// The sparsity pattern depends only on the grid shape and the bottom condition:
// built and analysed once, then only refactorised numerically.
void FluidSolver::ensure_pattern(const FluidGrid& g, bool drained) {
    if (g.nx == pattern_nx_ && g.nz == pattern_nz_ && drained == pattern_drained_) return;
    const int j_first = drained ? 1 : 0;
    const int rows = g.nz - j_first;
    const int n = rows * g.nx;
    std::vector<Eigen::Triplet<double>> t;
    auto unknown = [&](int i, int j) { return (j - j_first) * g.nx + i; };
    for (int j = j_first; j < g.nz; ++j)
        for (int i = 0; i < g.nx; ++i) {
            const int u = unknown(i, j);
            t.emplace_back(u, u, 1.0);
            if (g.nx > 1) {
                const int r = unknown(i + 1 == g.nx ? 0 : i + 1, j);
                t.emplace_back(std::max(u, r), std::min(u, r), 0.0);  // lower triangle only
            }
            if (j + 1 < g.nz) t.emplace_back(unknown(i, j + 1), u, 0.0);
        }
    matrix_.resize(n, n);
    matrix_.setFromTriplets(t.begin(), t.end());
    matrix_.makeCompressed();
    diag_.assign(n, -1);
    right_.assign(n, -1);
    up_.assign(n, -1);
    const double* base = matrix_.valuePtr();
    for (int j = j_first; j < g.nz; ++j)
        for (int i = 0; i < g.nx; ++i) {
            const int u = unknown(i, j);
            diag_[u] = static_cast<int>(&matrix_.coeffRef(u, u) - base);
            if (g.nx > 1) {
                const int r = unknown(i + 1 == g.nx ? 0 : i + 1, j);
                right_[u] =
                    static_cast<int>(&matrix_.coeffRef(std::max(u, r), std::min(u, r)) - base);
            }
            if (j + 1 < g.nz)
                up_[u] = static_cast<int>(&matrix_.coeffRef(unknown(i, j + 1), u) - base);
        }
    ldlt_.analyzePattern(matrix_);
    ++analyses_;
    pattern_nx_ = g.nx;
    pattern_nz_ = g.nz;
    pattern_drained_ = drained;
    rhs_.resize(n);
    solution_.resize(n);
}

// Backward Euler for the increment d = P' − P, matrix-free on the stencil.
// With the Jacobi form d = b + J·d (J the stencil of node-wise ratios a_f,
// rho = max_k Σ_f a_f < 1 its max-norm), any iterate's error is bounded by
// max|b + J·d − d|/(1 − rho) = max|z|/(1 − rho), so both paths below stop on a
// proven bound, without a confirming sweep:
//  - rho < kIterativeDominance (the usual case at DEM time steps): Jacobi
//    sweeps. Every node of a sweep is independent, so the sweep vectorises,
//    and a sweep contracts the error by rho: the bound is rho/(1 − rho)·(last
//    change).
//  - otherwise (long fluid steps, sub-cycling, high permeability): conjugate
//    gradients preconditioned by the diagonal. The system D·(I − J) is
//    symmetric positive definite; its iterations grow with sqrt of the
//    condition number (1 + rho)/(1 − rho) where Jacobi's grow with 1/(1 − rho).
// Returns false (p unspecified) when neither converged within its budget.
bool FluidSolver::relax_implicit(const FluidGrid& g, const FluidCoefficients& c, bool drained,
                                 double p_bottom, double dt, std::vector<double>& p) {
    const int nx = g.nx, first = drained ? nx : 0, n = g.size(), m = n - first;
    for (auto* v : {&b_, &ae_, &aw_, &an_, &as_, &diagonal_}) v->resize(n);
    // Padded by nx zeros on both sides (the flat stencil's out-of-grid
    // neighbours have zero coefficients): the old pressure and two iterates of
    // the increment (0 on a Dirichlet row).
    for (auto* v : {&padded_old_, &iterate_, &next_}) v->assign(n + 2 * nx, 0.0);
    double* ratio = next_.data();  // scratch until the iterations start
    ranges(m, [&](int lo, int hi) {
        const int f = first + lo;
        scaled_stencil_columns(hi - lo, 1.0 / dt, c.storage.data() + f, c.q.data() + f, c.s.data() + f,
                               tx_.data() + f, txl_.data() + f, tz_.data() + f, tzd_.data() + f,
                               b_.data() + f, ae_.data() + f, aw_.data() + f, an_.data() + f,
                               as_.data() + f, ratio + lo, diagonal_.data() + f);
    });
    const double rho = parallel_max(m, [&](int lo, int hi) { return max_abs(hi - lo, ratio + lo); });
    if (!(rho < 1.0)) return false;  // no storage: leave it to the direct solver
    std::fill(next_.begin(), next_.end(), 0.0);
    std::copy(old_.begin(), old_.end(), padded_old_.begin() + nx);
    const double* old = padded_old_.data() + nx;
    row_ends_.clear();
    for (int row = first; row < n; row += nx) row_ends_.push_back({b_[row], b_[row + nx - 1]});
    ranges(m, [&](int lo, int hi) {
        const int f = first + lo;
        add_flow_columns(hi - lo, nx, ae_.data() + f, aw_.data() + f, an_.data() + f, as_.data() + f, old + f,
                         b_.data() + f);
    });
    for (int row = first, r = 0; row < n; row += nx, ++r) {
        b_[row] = row_ends_[r].first + periodic_flow(nx, row, row, old);
        b_[row + nx - 1] = row_ends_[r].second + periodic_flow(nx, row + nx - 1, row, old);
    }
    // The first Jacobi iterate from d = 0 is b: the step's increment to within rho.
    const double scale = std::max(std::abs(p_bottom), max_abs(m, old + first));
    const double tolerance =
        std::max(kRoundingTolerance * scale, increment_tolerance_ * max_abs(m, b_.data() + first));
    double* increment = nullptr;
    const int used = rho < kIterativeDominance
                         ? jacobi_sweeps(nx, first, n, rho, tolerance, increment)
                         : conjugate_gradients(nx, first, n, rho, tolerance, increment);
    if (used < 0) return false;
    conserve_mass(g, c, drained, p_bottom, dt, old, increment);
    for (int k = first; k < n; ++k) p[k] = old[k] + increment[k];  // P' rounded once
    ++iterative_solves_;
    sweeps_ += used;
    return true;
}

// At a row's two ends (periodic neighbours): node k's stencil sum Σ_f a_f·v_nb
// and its flow Σ_f a_f·(v_nb − v_k); the flat column loops get these wrong.
double FluidSolver::periodic_sum(int nx, int k, int row, const double* v) const {
    const int left = k == row ? row + nx - 1 : k - 1, right = k == row + nx - 1 ? row : k + 1;
    return ae_[k] * v[right] + aw_[k] * v[left] + an_[k] * v[k + nx] + as_[k] * v[k - nx];
}

double FluidSolver::periodic_flow(int nx, int k, int row, const double* v) const {
    const int left = k == row ? row + nx - 1 : k - 1, right = k == row + nx - 1 ? row : k + 1;
    return ae_[k] * (v[right] - v[k]) + aw_[k] * (v[left] - v[k]) + an_[k] * (v[k + nx] - v[k]) +
           as_[k] * (v[k - nx] - v[k]);
}

// Jacobi sweeps from d = 0 on b_ and the stencil; returns the sweep count (−1
// if kMaxSweeps did not converge) and points `increment` at the result.
int FluidSolver::jacobi_sweeps(int nx, int first, int n, double rho, double tolerance,
                               double*& increment) {
    const int m = n - first;
    double* cur = iterate_.data() + nx;
    double* nxt = next_.data() + nx;
    const double bound_factor = rho / (1.0 - rho);
    for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
        ranges(m, [&](int lo, int hi) {
            const int f = first + lo;
            jacobi_columns(hi - lo, nx, b_.data() + f, ae_.data() + f, aw_.data() + f, an_.data() + f,
                           as_.data() + f, cur + f, nxt + f);
        });
        for (int row = first; row < n; row += nx)
            for (int k : {row, row + nx - 1}) nxt[k] = b_[k] + periodic_sum(nx, k, row, cur);
        const double change = parallel_max(
            m, [&](int lo, int hi) { return max_abs_difference(hi - lo, nxt + first + lo, cur + first + lo); });
        std::swap(cur, nxt);
        if (bound_factor * change <= tolerance) {
            increment = cur;
            return sweep + 1;
        }
    }
    return -1;
}

// Preconditioned conjugate gradients on D·(I − J)·d = D·b from d = 0, in the
// scaled variables: z = b − (I − J)·d is the preconditioned residual, and the
// inner products are weighted by the diagonal D. Returns the iteration count
// (−1 if kMaxConjugateIterations did not converge).
int FluidSolver::conjugate_gradients(int nx, int first, int n, double rho, double tolerance,
                                     double*& increment) {
    const int m = n - first;
    for (auto* v : {&residual_, &direction_, &product_}) v->assign(n + 2 * nx, 0.0);
    double* d = iterate_.data() + nx;  // 0
    double* z = residual_.data() + nx;
    double* dir = direction_.data() + nx;
    double* w = product_.data() + nx;
    const double* diag = diagonal_.data();
    std::copy(b_.begin() + first, b_.end(), z + first);
    std::copy(z + first, z + n, dir + first);
    double rz = weighted_dot(m, diag + first, z + first, z + first);
    const double bound_factor = 1.0 / (1.0 - rho);
    for (int it = 0; it < kMaxConjugateIterations; ++it) {
        if (bound_factor * parallel_max(m, [&](int lo, int hi) { return max_abs(hi - lo, z + first + lo); }) <=
            tolerance) {
            increment = d;
            return it;
        }
        ranges(m, [&](int lo, int hi) {
            const int f = first + lo;
            scaled_matrix_columns(hi - lo, nx, ae_.data() + f, aw_.data() + f, an_.data() + f, as_.data() + f,
                                  dir + f, w + f);
        });
        for (int row = first; row < n; row += nx)
            for (int k : {row, row + nx - 1}) w[k] = dir[k] - periodic_sum(nx, k, row, dir);
        const double curvature = weighted_dot(m, diag + first, dir + first, w + first);
        if (!(curvature > 0)) return -1;
        const double alpha = rz / curvature;
        ranges(m, [&](int lo, int hi) {
            for (int k = first + lo; k < first + hi; ++k) {
                d[k] += alpha * dir[k];
                z[k] -= alpha * w[k];
            }
        });
        const double rz_next = weighted_dot(m, diag + first, z + first, z + first);
        const double beta = rz_next / rz;
        rz = rz_next;
        ranges(m, [&](int lo, int hi) {
            for (int k = first + lo; k < first + hi; ++k) dir[k] = z[k] + beta * dir[k];
        });
    }
    return -1;
}

// The sweeps stop at a tolerance; what they leave is a residual whose sum over
// the grid is a fluid-mass error. Internal fluxes cancel in that sum and do not
// see a uniform shift of the increment, so one shift makes the global budget
// (storage = sources + bottom inflow) exact to rounding, whatever the
// tolerance. It also removes the uniform error mode, which Jacobi damps slowest
// in a sealed layer.
void FluidSolver::conserve_mass(const FluidGrid& g, const FluidCoefficients& c, bool drained,
                                double p_bottom, double dt, const double* old, double* increment) const {
    const int nx = g.nx, first = drained ? nx : 0, n = g.size();
    double stored = 0.0, sources = 0.0, capacity = 0.0;
    for (int k = first; k < n; ++k) {
        stored += c.storage[k] / dt * increment[k];
        sources += c.s[k] - c.q[k];
        capacity += c.storage[k] / dt;
    }
    if (drained)
        for (int i = 0; i < nx; ++i) {
            const int k = nx + i;  // first free row; tz_[i] is its face to the Dirichlet row
            sources += tz_[i] * (p_bottom - (old[k] + increment[k]));
            capacity += tz_[i];
        }
    if (!(capacity > 0)) return;
    const double shift = (sources - stored) / capacity;
    for (int k = first; k < n; ++k) increment[k] += shift;
}

// Backward Euler by sparse LDLT: the pattern is analysed once per grid shape,
// the values refactorised at every call.
void FluidSolver::solve_direct(const FluidGrid& g, const FluidCoefficients& c, bool drained,
                               double p_bottom, double dt, std::vector<double>& p) {
    const int j_first = drained ? 1 : 0;
    ensure_pattern(g, drained);
    double* value = matrix_.valuePtr();
    std::fill(value, value + matrix_.nonZeros(), 0.0);
    for (int j = j_first; j < g.nz; ++j)
        for (int i = 0; i < g.nx; ++i) {
            const int k = g.index(i, j);
            const int u = (j - j_first) * g.nx + i;
            value[diag_[u]] += c.storage[k] / dt;
            rhs_[u] = c.storage[k] / dt * old_[k] - c.q[k] + c.s[k];
            if (g.nx > 1) {
                value[diag_[u]] += tx_[k];
                value[diag_[(j - j_first) * g.nx + (i + 1 == g.nx ? 0 : i + 1)]] += tx_[k];
                value[right_[u]] -= tx_[k];
            }
            if (j + 1 < g.nz) {
                value[diag_[u]] += tz_[k];
                value[diag_[u + g.nx]] += tz_[k];
                value[up_[u]] -= tz_[k];
            }
            // The Dirichlet row below: its face adds to the diagonal and the known
            // reservoir pressure moves to the right-hand side.
            if (j == j_first && drained) {
                value[diag_[u]] += tz_[k - g.nx];
                rhs_[u] += tz_[k - g.nx] * p_bottom;
            }
        }
    ldlt_.factorize(matrix_);
    ++factorisations_;
    if (ldlt_.info() != Eigen::Success)
        throw std::runtime_error("pore-pressure matrix could not be factorised");
    solution_ = ldlt_.solve(rhs_);
    for (int j = j_first; j < g.nz; ++j)
        for (int i = 0; i < g.nx; ++i) p[g.index(i, j)] = solution_[(j - j_first) * g.nx + i];
}

void FluidSolver::step(const FluidGrid& g, const FluidCoefficients& c, FluidScheme scheme,
                       bool bottom_drained, double p_bottom, double dt, std::vector<double>& p) {
    build_transmissibilities(g, c, bottom_drained);
    // Below, `drained` means "row 0 is held": always on a cell grid, whose row
    // 0 owns no fluid (sealed, its face is closed and it shows the first
    // cell's pressure).
    const bool drained = held_bottom_row(g, bottom_drained);
    const int j_first = drained ? 1 : 0;
    if (g.cells() && !bottom_drained) p_bottom = p[g.index(0, 1)];
    if (drained)
        for (int i = 0; i < g.nx; ++i) p[g.index(i, 0)] = p_bottom;
    old_ = p;
    if (scheme == FluidScheme::explicit_euler) {
        const double limit = explicit_limit(g, c, drained);
        if (dt > limit)
            throw std::runtime_error("explicit fluid step " + std::to_string(dt) +
                                     " t0 exceeds its stability limit " + std::to_string(limit) +
                                     " t0 for the current permeability; use the implicit solver");
        for (int j = j_first; j < g.nz; ++j)
            for (int i = 0; i < g.nx; ++i) {
                const int k = g.index(i, j);
                const int left = g.index(i == 0 ? g.nx - 1 : i - 1, j);
                const int right = g.index(i + 1 == g.nx ? 0 : i + 1, j);
                double flow = tx_[k] * (old_[right] - old_[k]) + tx_[left] * (old_[left] - old_[k]);
                if (j + 1 < g.nz) flow += tz_[k] * (old_[k + g.nx] - old_[k]);
                if (j > 0) flow += tz_[k - g.nx] * (old_[k - g.nx] - old_[k]);
                p[k] = old_[k] + dt / c.storage[k] * (flow - c.q[k] + c.s[k]);
            }
    } else if (direct_only_ || !relax_implicit(g, c, drained, p_bottom, dt, p)) {
        solve_direct(g, c, drained, p_bottom, dt, p);
    }
    budget_ = FluidBudget{};
    for (int j = j_first; j < g.nz; ++j)
        for (int i = 0; i < g.nx; ++i) {
            const int k = g.index(i, j);
            const double stored = c.storage[k] * (p[k] - old_[k]) / dt;
            budget_.storage_rate += stored;
            budget_.solid_source += c.q[k];
            budget_.stretching += c.s[k];
            budget_.magnitude += std::abs(stored) + std::abs(c.q[k]) + std::abs(c.s[k]);
        }
    if (drained)
        for (int i = 0; i < g.nx; ++i) {
            const double inflow = tz_[i] * (p_bottom - p[g.index(i, 1)]);
            budget_.bottom_inflow += inflow;
            budget_.magnitude += std::abs(inflow);
        }
    if (g.cells() && !bottom_drained)
        for (int i = 0; i < g.nx; ++i) p[g.index(i, 0)] = p[g.index(i, 1)];
}

}  // namespace gouge
