#include "core/grains/contacts.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/parallel/balanced_split.h"
#include "core/parallel/thread_pool.h"
#include "core/rounding.h"

namespace gouge {

namespace {
// The pairs are done in chunks of rows with at most this many pairs, so the
// per-pair forces stay in L1 between the two passes.
constexpr int kChunkPairs = 512;

// Pass 1, the contact law of pairs [0, n) of a chunk: a free function on raw
// columns with no data-dependent branch (every pair is computed, untouched
// pairs are masked out by selects), so GCC vectorises it with gathers. A
// branchy loop is only fast while the branch predictor can remember which
// pairs touch, which it can for a few thousand grains and not beyond
// (docs/performance.md): this loop costs the same at any size.
// Out: the force on i of each pair (fcx, fcz) and its tangential part f_t;
// the spring is advanced, capped, or forgotten if the pair does not touch.
// Not inlined: inside its caller GCC loses the parameters' __restrict and
// does not vectorise.
__attribute__((noinline)) void pair_force_columns(
    int n, double box_length, double dt, double k_n, double k_t, double mu_g, const double* __restrict x,
    const double* __restrict z, const double* __restrict vx, const double* __restrict vz,
    const double* __restrict omega, const double* __restrict radius, const std::int32_t* __restrict owner,
    const std::int32_t* __restrict partner, const double* __restrict damping, double* __restrict shear,
    double* __restrict fcx, double* __restrict fcz, double* __restrict ft) {
    const double inv_l = 1.0 / box_length;
    for (int k = 0; k < n; ++k) {
        const int i = owner[k], j = partner[k];
        const double dx = periodic_dx(x[i] - x[j], box_length, inv_l);
        const double dz = z[i] - z[j];
        const double ri = radius[i], rj = radius[j];
        const double reach = ri + rj;
        const double r2 = dx * dx + dz * dz;
        const bool touching = r2 < reach * reach;
        // Unit normal from j to i and tangent t = (-nz, nx).
        const double r = std::sqrt(r2);
        const double inv_r = 1.0 / r;
        const double nx = dx * inv_r, nz = dz * inv_r;
        // Relative velocity of i's contact point with respect to j's.
        const double dvx = vx[i] - vx[j], dvz = vz[i] - vz[j];
        const double v_n = dvx * nx + dvz * nz;
        const double v_t = -dvx * nz + dvz * nx - (ri * omega[i] + rj * omega[j]);
        const double f_n = normal_force(k_n, damping[k], reach - r, v_n);
        // tangential_force() of contact_law.h, with its branch as selects.
        const double xi = shear[k] + v_t * dt;
        const double trial = -k_t * xi;
        const double cap = mu_g * f_n;
        const bool sliding = std::abs(trial) > cap;  // never with k_t = 0: the quotient is not used
        const double capped = std::copysign(cap, trial);
        const double f_t = sliding ? capped : trial;
        shear[k] = touching ? (sliding ? -capped / k_t : xi) : 0.0;  // a broken contact forgets its spring
        const double fn_on = touching ? f_n : 0.0, ft_on = touching ? f_t : 0.0;
        fcx[k] = fn_on * nx - ft_on * nz;
        fcz[k] = fn_on * nz + ft_on * nx;
        ft[k] = ft_on;
    }
}
}  // namespace

// Rows [first, last) of the chunk that starts at `first`: at least one row,
// at most kChunkPairs pairs if more. The threaded pass uses the same chunks:
// the vectorised loop of pass 1 rounds a chunk's last few pairs (its scalar
// remainder) differently from the rest, so a pair's bits depend on where its
// chunk starts and ends.
// (row_start ascends: the last row whose end is within kChunkPairs of the
// chunk's start is found by bisection.)
static int chunk_end(const std::int32_t* row_start, int first, int n) {
    const std::int32_t* past = std::upper_bound(row_start + first + 1, row_start + n + 1,
                                                row_start[first] + kChunkPairs);
    return std::max(first + 1, static_cast<int>(past - row_start) - 1);
}

// Pass 1 of the chunk of rows [first, last) into the pass's columns at the
// chunks' own pair indices.
static void chunk_pair_forces(int first, int last, Grains& g, NeighbourList& list, const ContactLaw& law,
                              double box_length, double dt, PairForces& f) {
    const int k0 = list.row_start[first], pairs = list.row_start[last] - k0;
    pair_force_columns(pairs, box_length, dt, law.k_n, law.k_t, law.mu_g, g.x.data(), g.z.data(), g.vx.data(),
                       g.vz.data(), g.omega.data(), g.radius.data(), list.owner.data() + k0,
                       list.partner.data() + k0, list.damping.data() + k0, list.shear.data() + k0, f.fx.data() + k0,
                       f.fz.data() + k0, f.ft.data() + k0);
}

// The sums of grains [first, last), each gathered from the pair forces:
// from 0, −f of every pair that lists it (ascending row), then its own
// row's sum from 0: the additions, in order, of a loop over the rows that
// adds each pair's force to both of its grains. Every pair that lists a
// grain of these rows belongs to an earlier row, so once pass 1 has done
// the chunk that ends at `last` they are all known. Grains marked in `skip`
// (if given) are left alone.
// Not inlined, for the parameters' __restrict (as pair_force_columns).
__attribute__((noinline)) static void gather_grain_forces(
    int first, int last, const std::uint8_t* __restrict skip, const std::int32_t* __restrict row_start,
    const std::int32_t* __restrict incoming_start,
    const std::int32_t* __restrict incoming, const double* __restrict radius, const double* __restrict pfx,
    const double* __restrict pfz, const double* __restrict pft, double* __restrict fx, double* __restrict fz,
    double* __restrict torque) {
    for (int i = first; i < last; ++i) {
        if (skip && skip[i]) continue;
        const double ri = radius[i];
        double ax = 0.0, az = 0.0, at = 0.0;
        for (int m = incoming_start[i]; m < incoming_start[i + 1]; ++m) {
            const int q = incoming[m];
            ax -= pfx[q];
            az -= pfz[q];
            at = minus_product(at, ri, pft[q]);
        }
        double rx = 0.0, rz = 0.0, rt = 0.0;
        for (int k = row_start[i]; k < row_start[i + 1]; ++k) {
            rx += pfx[k];
            rz += pfz[k];
            rt = minus_product(rt, ri, pft[k]);
        }
        // minus_product: the torque's terms rounded once each, as the form
        // before this gather (`torque -= r·f_t`, contracted) rounded them.
        fx[i] = ax + rx;
        fz[i] = az + rz;
        torque[i] = at + rt;
    }
}

// The serial pass: each chunk's pair forces, then the sums of its rows'
// grains.
void compute_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                            double dt) {
    const int n = g.size();
    if (list.owner.size() != list.partner.size()) index_pair_owners(list);
    static thread_local PairForces pair;
    pair.fit(list.pairs());
    const std::int32_t* row_start = list.row_start.data();
    for (int first = 0; first < n;) {
        const int last = chunk_end(row_start, first, n);
        chunk_pair_forces(first, last, g, list, law, box_length, dt, pair);
        gather_grain_forces(first, last, nullptr, row_start, list.incoming_start.data(), list.incoming.data(),
                            g.radius.data(), pair.fx.data(), pair.fz.data(), pair.ft.data(), g.fx.data(),
                            g.fz.data(), g.torque.data());
        first = last;
    }
}

// The threaded pass. Rows are split into one block of whole chunks (the
// serial pass's) per thread; each thread runs the serial pass over its
// block's chunks, into the one set of pair-force columns, and gathers the
// sum of every grain whose listing pairs all lie in its own block. A grain
// that a row of an *earlier* block lists (about one cell row at the start
// of each block, and the bottom wall, which the first rows touch) is put
// off: once every block is done, a second parallel loop gathers its sum
// from the same columns, by the same function, in the same order. Grains
// are sorted by cell, so these are 1–3 % of the grains on two threads.
//
// Where the blocks end does not change a bit, so they follow the threads'
// speeds: two cores of a shared machine can differ by a third, and then
// equal blocks leave the faster one waiting. Each block's time is measured,
// and at a new list, or when the shares are off, the pairs are split in
// proportion to the measured speeds. Each thread keeps its block
// (ThreadPool::run_affine), and the step's elementwise loops give it the
// same grains (affine_range), so its grains stay in its core's cache.

// How many passes the blocks' times are measured over before the shares are
// checked, and how far a share must be off before the blocks move (moving
// them costs a pass over the pairs).
constexpr int kPassesPerBalanceCheck = 32;
constexpr double kShareTolerance = 0.01;

// The share of the pairs for each block with which every thread would take
// as long: in proportion to the pairs per second its thread did since the
// last check, each kept within a factor 3 of equal. False (and `shares`
// untouched) while a block lacks a measurement.
static bool measured_shares(const ContactScratch& s, std::vector<double>& shares) {
    const int blocks = static_cast<int>(s.block.size());
    std::vector<double> speed(blocks);
    for (int b = 0; b < blocks; ++b) {
        const ContactScratch::Block& block = s.block[b];
        if (block.busy_seconds <= 0.0 || block.busy_pairs == 0) return false;
        speed[b] = block.busy_pairs / block.busy_seconds;
    }
    shares = equal_time_shares(speed);
    return true;
}

static void reset_measurements(ContactScratch& s) {
    for (ContactScratch::Block& block : s.block) {
        block.busy_seconds = 0.0;
        block.busy_pairs = 0;
    }
    s.passes_measured = 0;
}

// Blocks of whole chunks with the pair counts of s.share, as near as the
// chunks allow: each block starts at the chunk start nearest its target.
static void partition_blocks(const NeighbourList& list, ContactScratch& s) {
    const int blocks = static_cast<int>(s.share.size());
    const int chunks = static_cast<int>(s.chunk_rows.size()) - 1, pairs = list.pairs();
    auto pairs_before = [&](int c) { return list.row_start[s.chunk_rows[c]]; };
    s.block_rows.assign(blocks + 1, s.chunk_rows[chunks]);
    s.block_rows[0] = 0;
    double cumulative = 0.0;
    for (int b = 1, c = 0; b < blocks; ++b) {
        cumulative += s.share[b - 1];
        const double target = pairs * cumulative;
        while (c < chunks && pairs_before(c + 1) <= target) ++c;  // chunk c holds the target
        if (c < chunks && pairs_before(c + 1) - target < target - pairs_before(c)) ++c;
        s.block_rows[b] = s.chunk_rows[c];
    }
    s.block.resize(blocks);
}

// Whether the blocks should move to the measured shares (then s.share is
// set to them): at a new list, or at a check when a share is off by more
// than kShareTolerance.
static bool rebalance(bool new_list, ContactScratch& s) {
    if (!new_list && ++s.passes_measured < kPassesPerBalanceCheck) return false;
    std::vector<double> shares;
    bool move = new_list;
    if (measured_shares(s, shares)) {
        for (std::size_t b = 0; b < shares.size(); ++b) move |= std::abs(shares[b] - s.share[b]) > kShareTolerance;
        if (move) s.share = shares;
    }
    reset_measurements(s);
    return move;
}

// Which grains a row of an earlier block lists (their sums are put off):
// those whose first listing pair's row lies before their own block.
static void mark_listed_earlier(const NeighbourList& list, int n, ContactScratch& s) {
    s.listed_earlier.assign(n, 0);
    s.put_off_grains.clear();
    for (int b = 0; b < static_cast<int>(s.block.size()); ++b)
        for (int j = s.block_rows[b]; j < s.block_rows[b + 1]; ++j) {
            const int first = list.incoming_start[j];
            if (first < list.incoming_start[j + 1] && list.owner[list.incoming[first]] < s.block_rows[b]) {
                s.listed_earlier[j] = 1;
                s.put_off_grains.push_back(j);
            }
        }
}

// Block b: pass 1 chunk by chunk, each chunk's rows' sums gathered at once,
// as in the serial pass, except the put-off grains'. Writes only its own
// pairs' forces and its own grains' sums.
static void fused_block(int b, Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                        double dt, ContactScratch& s) {
    const auto started = std::chrono::steady_clock::now();
    const int n = g.size(), start = s.block_rows[b], end = s.block_rows[b + 1];
    const std::int32_t* row_start = list.row_start.data();
    for (int first = start; first < end;) {
        const int last = chunk_end(row_start, first, n);
        chunk_pair_forces(first, last, g, list, law, box_length, dt, s.pair);
        gather_grain_forces(first, last, s.listed_earlier.data(), row_start, list.incoming_start.data(),
                            list.incoming.data(), g.radius.data(), s.pair.fx.data(), s.pair.fz.data(),
                            s.pair.ft.data(), g.fx.data(), g.fz.data(), g.torque.data());
        first = last;
    }
    ContactScratch::Block& out = s.block[b];
    out.busy_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    out.busy_pairs += row_start[end] - row_start[start];
}

// The put-off sums of grains [begin, end), gathered from the pass's
// columns as the serial pass gathers them.
static void add_put_off(int begin, int end, Grains& g, const ContactScratch& s) {
    const NeighbourList& list = *s.list;
    auto j_at = std::lower_bound(s.put_off_grains.begin(), s.put_off_grains.end(), begin);
    for (; j_at != s.put_off_grains.end() && *j_at < end; ++j_at)
        gather_grain_forces(*j_at, *j_at + 1, nullptr, list.row_start.data(), list.incoming_start.data(),
                            list.incoming.data(), g.radius.data(), s.pair.fx.data(), s.pair.fz.data(),
                            s.pair.ft.data(), g.fx.data(), g.fz.data(), g.torque.data());
}

void affine_range(const ContactScratch& s, int part, int parts, int n, int& begin, int& end) {
    if (static_cast<int>(s.block_rows.size()) != parts + 1) {
        range_of_part(n, parts, part, 8, begin, end);
        return;
    }
    // Block ends rounded down to a multiple of 8 (ranges of elementwise loops
    // stay vector-aligned), clipped to n.
    auto edge = [&](int p) { return p == parts ? n : std::min(n, s.block_rows[p] - s.block_rows[p] % 8); };
    begin = edge(part);
    end = std::max(begin, edge(part + 1));
}

void start_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length, double dt,
                          ThreadPool& pool, ContactScratch& s, const std::function<void()>& beside) {
    const int n = g.size();
    s.sums_put_off = pool.size() > 1;
    if (!s.sums_put_off) {
        if (beside) beside();
        compute_contact_forces(g, list, law, box_length, dt);
        return;
    }
    // Per list: the serial pass's chunks; then the blocks and which grains
    // are put off, per list and whenever the threads' speeds call for it.
    if (list.owner.size() != list.partner.size()) index_pair_owners(list);
    const bool new_list = s.layout_id != list.layout_id || s.chunk_rows.empty() || s.chunk_rows.back() != n ||
                          static_cast<int>(s.share.size()) != pool.size();
    if (new_list) {
        s.chunk_rows.assign(1, 0);
        for (int first = 0; first < n;) s.chunk_rows.push_back(first = chunk_end(list.row_start.data(), first, n));
        s.layout_id = list.layout_id;
        if (static_cast<int>(s.share.size()) != pool.size()) {
            s.share.assign(pool.size(), 1.0 / pool.size());
            s.block.assign(pool.size(), {});
        }
    }
    if (rebalance(new_list, s)) {
        partition_blocks(list, s);
        mark_listed_earlier(list, n, s);
    }
    s.pair.fit(list.pairs());
    s.list = &list;
    auto block = [&](int b) { fused_block(b, g, list, law, box_length, dt, s); };
    if (beside) pool.run_affine_beside(beside, block);
    else pool.run_affine(block);
}

void finish_contact_forces(Grains& g, const ContactScratch& s, int begin, int end) {
    if (s.sums_put_off && begin < end) add_put_off(begin, end, g, s);
}

void compute_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                            double dt, ThreadPool& pool, ContactScratch& s) {
    start_contact_forces(g, list, law, box_length, dt, pool, s);
    if (!s.sums_put_off) return;
    pool.run_affine([&](int part) {
        int begin, end;
        affine_range(s, part, pool.size(), g.size(), begin, end);
        finish_contact_forces(g, s, begin, end);
    });
}

std::vector<ContactForce> contact_forces(const Grains& g, const NeighbourList& list, const ContactLaw& law,
                                         double box_length) {
    std::vector<ContactForce> out;
    const double inv_l = 1.0 / box_length;
    for (int i = 0; i < g.size(); ++i)
        for (int k = list.row_start[i]; k < list.row_start[i + 1]; ++k) {
            const int j = list.partner[k];
            const double dx = periodic_dx(g.x[i] - g.x[j], box_length, inv_l), dz = g.z[i] - g.z[j];
            const double reach = g.radius[i] + g.radius[j];
            const double r2 = dx * dx + dz * dz;
            if (r2 >= reach * reach) continue;
            const double r = std::sqrt(r2);
            const double nx = dx / r, nz = dz / r;
            const double v_n = (g.vx[i] - g.vx[j]) * nx + (g.vz[i] - g.vz[j]) * nz;
            out.push_back({g.id[i], g.id[j], normal_force(law.k_n, list.damping[k], reach - r, v_n),
                           -law.k_t * list.shear[k]});
        }
    return out;
}

std::vector<int> contacts_per_grain(const Grains& g, const NeighbourList& list, double box_length) {
    std::vector<int> count(g.size(), 0);
    const double inv_l = 1.0 / box_length;
    for (int i = 0; i < g.size(); ++i)
        for (int k = list.row_start[i]; k < list.row_start[i + 1]; ++k) {
            const int j = list.partner[k];
            const double dx = periodic_dx(g.x[i] - g.x[j], box_length, inv_l);
            const double dz = g.z[i] - g.z[j];
            const double reach = g.radius[i] + g.radius[j];
            if (dx * dx + dz * dz < reach * reach) {
                ++count[i];
                ++count[j];
            }
        }
    return count;
}

}  // namespace gouge
