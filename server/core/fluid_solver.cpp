#include "core/fluid_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/permeability.h"

namespace gouge {

namespace {
// Below this diagonal dominance the matrix-free path is used: each Gauss–Seidel
// sweep shrinks the error at least by this factor.
constexpr double kIterativeDominance = 0.5;
// Stop when a sweep changes no node by more than this fraction of max |P|
// (near the rounding of the storage term); else fall back to the direct solver.
constexpr double kIterativeTolerance = 1e-14;
constexpr int kMaxSweeps = 60;
}  // namespace

void FluidSolver::build_transmissibilities(const FluidGrid& g, const FluidCoefficients& c) {
    const int n = g.size();
    tx_.assign(n, 0.0);
    tz_.assign(n, 0.0);
    const double dx = g.dx(), dz = g.dz();
    for (int j = 0; j < g.nz; ++j)
        for (int i = 0; i < g.nx; ++i) {
            const int k = g.index(i, j);
            // x faces have the row's control height; with nx = 1 there is no x flow.
            if (g.nx > 1) {
                const int r = g.index(i + 1 == g.nx ? 0 : i + 1, j);
                tx_[k] = face_permeability(c.k[k], c.k[r]) * g.row_height(j) / dx / c.eta;
            }
            if (j + 1 < g.nz) tz_[k] = face_permeability(c.k[k], c.k[k + g.nx]) * dx / dz / c.eta;
        }
}

double FluidSolver::explicit_limit(const FluidGrid& g, const FluidCoefficients& c,
                                   bool bottom_drained) {
    FluidSolver scratch;
    scratch.build_transmissibilities(g, c);
    double limit = std::numeric_limits<double>::infinity();
    for (int j = bottom_drained ? 1 : 0; j < g.nz; ++j)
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

// Backward Euler by Gauss–Seidel sweeps on the stencil, from the old pressure.
// Returns false (p unspecified) when the system is not dominant enough or the
// sweeps did not converge.
bool FluidSolver::relax_implicit(const FluidGrid& g, const FluidCoefficients& c, bool drained,
                                 double p_bottom, double dt, std::vector<double>& p) {
    const int j_first = drained ? 1 : 0;
    const int n = g.size();
    diagonal_.assign(n, 0.0);
    rhs_nodes_.assign(n, 0.0);
    double dominance = 0.0, scale = 0.0;
    for (int j = j_first; j < g.nz; ++j)
        for (int i = 0; i < g.nx; ++i) {
            const int k = g.index(i, j);
            const int left = g.index(i == 0 ? g.nx - 1 : i - 1, j);
            double t = tx_[k] + tx_[left];
            if (j + 1 < g.nz) t += tz_[k];
            if (j > 0) t += tz_[k - g.nx];  // includes the Dirichlet face below row 1
            const double storage = c.storage[k] / dt;
            diagonal_[k] = storage + t;
            rhs_nodes_[k] = storage * old_[k] - c.q[k] + c.s[k];
            dominance = std::max(dominance, t / diagonal_[k]);
            scale = std::max(scale, std::abs(old_[k]));
        }
    if (!(dominance < kIterativeDominance)) return false;
    // Scaled stencil: p_k = b_k + Σ a_f·p_nb, with a_f = T_f/diagonal.
    for (int k = 0; k < n; ++k) {
        if (diagonal_[k] == 0) continue;
        const double inv = 1.0 / diagonal_[k];
        rhs_nodes_[k] *= inv;
        scale = std::max(scale, std::abs(rhs_nodes_[k]));
    }
    scale = std::max(scale, std::abs(p_bottom));
    const double tolerance = kIterativeTolerance * scale;
    const int nx = g.nx;
    for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
        double change = 0.0;
        for (int j = j_first; j < g.nz; ++j) {
            const int row = j * nx;
            const bool has_up = j + 1 < g.nz, has_down = j > 0;
            for (int i = 0; i < nx; ++i) {
                const int k = row + i;
                const int left = row + (i == 0 ? nx - 1 : i - 1);
                const int right = row + (i + 1 == nx ? 0 : i + 1);
                double sum = diagonal_[k] * rhs_nodes_[k] + tx_[k] * p[right] + tx_[left] * p[left];
                if (has_up) sum += tz_[k] * p[k + nx];
                if (has_down) sum += tz_[k - nx] * p[k - nx];
                const double next = sum / diagonal_[k];
                change = std::max(change, std::abs(next - p[k]));
                p[k] = next;
            }
        }
        if (change <= tolerance) {
            ++iterative_solves_;
            sweeps_ += sweep + 1;
            return true;
        }
    }
    return false;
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
                       bool drained, double p_bottom, double dt, std::vector<double>& p) {
    build_transmissibilities(g, c);
    const int j_first = drained ? 1 : 0;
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
            budget_.storage_rate += c.storage[k] * (p[k] - old_[k]) / dt;
            budget_.solid_source += c.q[k];
            budget_.stretching += c.s[k];
        }
    if (drained)
        for (int i = 0; i < g.nx; ++i)
            budget_.bottom_inflow += tz_[i] * (p_bottom - p[g.index(i, 1)]);
}

}  // namespace gouge
