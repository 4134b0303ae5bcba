#include "core/grains/contacts.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/parallel/balanced_split.h"
#include "core/parallel/thread_pool.h"
#include "core/rounding.h"

namespace gouge {

namespace {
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

// One grain's contact sum in the order every pass keeps (contact_gather.h):
// from 0, −f of each pair that lists the grain (ascending row); apart, from
// 0, +f of each pair of its own row; the two added at the end. The torque's
// terms are rounded once each (minus_product), as `torque -= r·f_t`,
// contracted by GCC, rounded them in the scatter this gather replaced.
struct GrainSum {
    double r;  // the grain's radius
    double lx = 0.0, lz = 0.0, lt = 0.0, ox = 0.0, oz = 0.0, ot = 0.0;
    void listed(double fx, double fz, double ft) {
        lx -= fx;
        lz -= fz;
        lt = minus_product(lt, r, ft);
    }
    void own(double fx, double fz, double ft) {
        ox += fx;
        oz += fz;
        ot = minus_product(ot, r, ft);
    }
    void store(int i, double* fx, double* fz, double* torque) const {
        fx[i] = lx + ox;
        fz[i] = lz + oz;
        torque[i] = lt + ot;
    }
};

// The sums of the grains of rows [first, last), the rows of one chunk, from
// the ring (own_offset: a row pair's ring slot less its pair index).
// Deferred grains (contact_gather.h) are left to gather_deferred.
// Not inlined, for the parameters' __restrict (as pair_force_columns).
__attribute__((noinline)) static void gather_chunk(
    int first, int last, int own_offset, const std::uint8_t* __restrict deferred,
    const std::int32_t* __restrict row_start, const std::int32_t* __restrict incoming_start,
    const std::int32_t* __restrict incoming_slot, const double* __restrict radius, const double* __restrict rfx,
    const double* __restrict rfz, const double* __restrict rft, double* __restrict fx, double* __restrict fz,
    double* __restrict torque) {
    for (int i = first; i < last; ++i) {
        if (deferred[i]) continue;
        GrainSum sum{radius[i]};
        for (int m = incoming_start[i]; m < incoming_start[i + 1]; ++m) {
            const int q = incoming_slot[m];
            sum.listed(rfx[q], rfz[q], rft[q]);
        }
        for (int k = row_start[i] + own_offset; k < row_start[i + 1] + own_offset; ++k)
            sum.own(rfx[k], rfz[k], rft[k]);
        sum.store(i, fx, fz, torque);
    }
}

// Chunk c of `plan` on the thread whose ring is `ring`: the law of its
// pairs into its ring slots, the forces of deferred grains' pairs on to the
// side column, and the sums of its rows' other grains.
static void chunk_pass(int c, Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                       double dt, const GatherPlan& plan, PairForces& ring, PairForces& side) {
    const int first = plan.chunk_rows[c], last = plan.chunk_rows[c + 1];
    const int k0 = list.row_start[first], pairs = list.row_start[last] - k0, base = plan.ring_base(c);
    pair_force_columns(pairs, box_length, dt, law.k_n, law.k_t, law.mu_g, g.x.data(), g.z.data(), g.vx.data(),
                       g.vz.data(), g.omega.data(), g.radius.data(), list.owner.data() + k0,
                       list.partner.data() + k0, list.damping.data() + k0, list.shear.data() + k0,
                       ring.fx.data() + base, ring.fz.data() + base, ring.ft.data() + base);
    for (int e = plan.copy_begin[c]; e < plan.copy_begin[c + 1]; ++e) {
        side.fx[plan.copy_to[e]] = ring.fx[plan.copy_from[e]];
        side.fz[plan.copy_to[e]] = ring.fz[plan.copy_from[e]];
        side.ft[plan.copy_to[e]] = ring.ft[plan.copy_from[e]];
    }
    gather_chunk(first, last, base - k0, plan.deferred.data(), list.row_start.data(), list.incoming_start.data(),
                 plan.incoming_slot.data(), g.radius.data(), ring.fx.data(), ring.fz.data(), ring.ft.data(),
                 g.fx.data(), g.fz.data(), g.torque.data());
}

// The sums of the deferred grains in [begin, end), from the side column,
// where each one's terms lie in the order of its sum.
static void gather_deferred(int begin, int end, Grains& g, const GatherPlan& plan, const PairForces& side) {
    const auto first = std::lower_bound(plan.deferred_grains.begin(), plan.deferred_grains.end(), begin);
    for (auto at = first; at != plan.deferred_grains.end() && *at < end; ++at) {
        const int d = static_cast<int>(at - plan.deferred_grains.begin()), j = *at;
        GrainSum sum{g.radius[j]};
        for (int m = plan.side_in[d]; m < plan.side_row[d]; ++m) sum.listed(side.fx[m], side.fz[m], side.ft[m]);
        for (int m = plan.side_row[d]; m < plan.side_in[d + 1]; ++m) sum.own(side.fx[m], side.fz[m], side.ft[m]);
        sum.store(j, g.fx.data(), g.fz.data(), g.torque.data());
    }
}

// The plan's chunks for this list, made again when the list is new;
// whether they were.
static bool chunks_for(NeighbourList& list, GatherPlan& plan) {
    if (list.owner.size() != list.partner.size()) index_pair_owners(list);
    if (plan.layout_id == list.layout_id && !plan.chunk_rows.empty()) return false;
    plan_chunks(list, plan);
    return true;
}

// The plan's deferred grains for this split of the rows (after chunks_for).
static void deferred_for(const NeighbourList& list, const std::vector<std::int32_t>& block_rows,
                         GatherPlan& plan) {
    if (plan.block_rows != block_rows) plan_deferred(list, block_rows, plan);
}

// The serial pass: chunk by chunk, then the deferred grains.
void compute_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                            double dt) {
    static thread_local GatherPlan plan;
    static thread_local PairForces ring, side;
    static thread_local std::vector<std::int32_t> one_block;
    const int n = g.size();
    one_block = {0, n};
    chunks_for(list, plan);
    deferred_for(list, one_block, plan);
    ring.fit(plan.ring_slots());
    side.fit(plan.side_in.back());
    for (int c = 0; c < plan.chunks(); ++c) chunk_pass(c, g, list, law, box_length, dt, plan, ring, side);
    gather_deferred(0, n, g, plan, side);
}

// The threaded pass. Rows are split into one block of whole chunks (the
// serial pass's) per thread; each thread runs the serial pass's chunks of
// its block, with a ring of its own, and gathers at once the sum of every
// grain whose listing pairs all lie in its own block. A grain that a row of
// an *earlier* block lists (about one cell row at the start of each block)
// is deferred, like the bottom wall's grains (contact_gather.h): once every
// block is done, a second parallel loop gathers it from the side column.
// Grains are sorted by cell, so these are 1–3 % of the grains on two
// threads.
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
    const std::vector<std::int32_t>& chunk_rows = s.plan.chunk_rows;
    const int chunks = s.plan.chunks(), pairs = list.pairs();
    auto pairs_before = [&](int c) { return list.row_start[chunk_rows[c]]; };
    s.block_rows.assign(blocks + 1, chunk_rows[chunks]);
    s.block_rows[0] = 0;
    double cumulative = 0.0;
    for (int b = 1, c = 0; b < blocks; ++b) {
        cumulative += s.share[b - 1];
        const double target = pairs * cumulative;
        while (c < chunks && pairs_before(c + 1) <= target) ++c;  // chunk c holds the target
        if (c < chunks && pairs_before(c + 1) - target < target - pairs_before(c)) ++c;
        s.block_rows[b] = chunk_rows[c];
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

// Block b: the serial pass's chunks of its rows, on its own ring. Writes
// only its own pairs' forces and springs, its deferred grains' side slots
// and its other grains' sums.
static void fused_block(int b, Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                        double dt, ContactScratch& s) {
    const auto started = std::chrono::steady_clock::now();
    ContactScratch::Block& out = s.block[b];
    out.ring.fit(s.plan.ring_slots());
    const int start = s.block_rows[b], end = s.block_rows[b + 1];
    for (int c = s.plan.chunk_of_row[start]; s.plan.chunk_rows[c] < end; ++c)
        chunk_pass(c, g, list, law, box_length, dt, s.plan, out.ring, s.side);
    out.busy_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    out.busy_pairs += list.row_start[end] - list.row_start[start];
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
    s.sums_put_off = pool.size() > 1;
    if (!s.sums_put_off) {
        if (beside) beside();
        compute_contact_forces(g, list, law, box_length, dt);
        return;
    }
    // Per list: the serial pass's chunks; then the blocks and which grains
    // are deferred, per list and whenever the threads' speeds call for it.
    bool new_list = chunks_for(list, s.plan);
    if (static_cast<int>(s.share.size()) != pool.size()) {
        s.share.assign(pool.size(), 1.0 / pool.size());
        s.block.assign(pool.size(), {});
        new_list = true;
    }
    if (rebalance(new_list, s)) partition_blocks(list, s);
    deferred_for(list, s.block_rows, s.plan);
    s.side.fit(s.plan.side_in.back());
    auto block = [&](int b) { fused_block(b, g, list, law, box_length, dt, s); };
    if (beside) pool.run_affine_beside(beside, block);
    else pool.run_affine(block);
}

void finish_contact_forces(Grains& g, const ContactScratch& s, int begin, int end) {
    if (s.sums_put_off && begin < end) gather_deferred(begin, end, g, s.plan, s.side);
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
