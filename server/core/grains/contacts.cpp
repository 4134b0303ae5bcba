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
static int chunk_end(const std::int32_t* row_start, int first, int n) {
    int last = first + 1;
    while (last < n && row_start[last + 1] - row_start[first] <= kChunkPairs) ++last;
    return last;
}

// The per-pair forces of one chunk (pass 1's output), one set of buffers per
// thread: a chunk's forces stay in L1 between the two passes.
struct ChunkForces {
    std::vector<double> fx, fz, ft;
};

// Pass 1 of the chunk of rows [first, last) into `c`, indexed by the pair's
// place in the chunk: the serial pass and the threaded one both compute
// every chunk through this function, with the same chunks.
static void chunk_pair_forces(int first, int last, Grains& g, NeighbourList& list, const ContactLaw& law,
                              double box_length, double dt, ChunkForces& c) {
    const int k0 = list.row_start[first], pairs = list.row_start[last] - k0;
    if (static_cast<int>(c.fx.size()) < pairs) {
        c.fx.resize(pairs);
        c.fz.resize(pairs);
        c.ft.resize(pairs);
    }
    pair_force_columns(pairs, box_length, dt, law.k_n, law.k_t, law.mu_g, g.x.data(), g.z.data(), g.vx.data(),
                       g.vz.data(), g.omega.data(), g.radius.data(), list.owner.data() + k0,
                       list.partner.data() + k0, list.damping.data() + k0, list.shear.data() + k0, c.fx.data(),
                       c.fz.data(), c.ft.data());
}

// Pass 2 adds each chunk's pair forces to both grains, row by row in pair
// order: the same sums in the same order as a single loop over the rows.
void compute_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                            double dt) {
    const int n = g.size();
    std::fill(g.fx.begin(), g.fx.end(), 0.0);
    std::fill(g.fz.begin(), g.fz.end(), 0.0);
    std::fill(g.torque.begin(), g.torque.end(), 0.0);
    if (list.owner.size() != list.partner.size()) index_pair_owners(list);

    const double* __restrict radius = g.radius.data();
    double* __restrict fx = g.fx.data();
    double* __restrict fz = g.fz.data();
    double* __restrict torque = g.torque.data();
    const std::int32_t* __restrict partner = list.partner.data();
    const std::int32_t* __restrict row_start = list.row_start.data();
    static thread_local ChunkForces chunk;

    for (int first = 0; first < n;) {
        const int last = chunk_end(row_start, first, n);
        const int k0 = row_start[first];
        chunk_pair_forces(first, last, g, list, law, box_length, dt, chunk);
        const double* __restrict cfx = chunk.fx.data();
        const double* __restrict cfz = chunk.fz.data();
        const double* __restrict cft = chunk.ft.data();
        for (int i = first; i < last; ++i) {
            const double ri = radius[i];
            double fxi = 0.0, fzi = 0.0, ti = 0.0;
            for (int k = row_start[i]; k < row_start[i + 1]; ++k) {
                const int j = partner[k], q = k - k0;  // q: the pair's place in the chunk
                fxi += cfx[q];
                fzi += cfz[q];
                ti -= ri * cft[q];
                fx[j] -= cfx[q];
                fz[j] -= cfz[q];
                torque[j] -= radius[j] * cft[q];
            }
            fx[i] += fxi;
            fz[i] += fzi;
            torque[i] += ti;
        }
        first = last;
    }
}

// The threaded pass. Rows are split into one block of whole chunks per
// thread. The serial sum of grain j is: from 0, −f of every pair (i, j) in
// ascending row i (i < j: a half list), then j's own row sum. Every row of a
// block is processed by one thread in ascending order, so a grain that only
// rows of its own block list gets exactly the serial sum from the serial
// scatter, fused into pass 1 as in the serial pass. A grain that a row of an
// *earlier* block lists (about one cell row at the start of each block, and
// the bottom wall, which the first rows touch) has its sum put off:
//  - the first block that lists it adds its pairs to a prefix sum of its
//    own (the serial sum's first terms: no row before that block lists it);
//  - every later block records, in row order, the forces of its pairs with
//    it, and its own block the grain's row sum;
//  - a second parallel loop starts from the prefix and adds the records in
//    the serial order.
// Grains are sorted by cell, so these are 1–3 % of the grains on two
// threads, and on two threads nearly all of their terms are in the prefix,
// which is three numbers per grain to read from the other core's cache.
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

// The partners that rows of block b list beyond the block (each thread its
// own vector); marked afterwards as listed by an earlier block.
static void find_crossing_partners(int b, const NeighbourList& list, ContactScratch& s) {
    const int end = s.block_rows[b + 1];
    std::vector<std::int32_t>& out = s.block[b].crossing;
    out.clear();
    for (int k = list.row_start[s.block_rows[b]]; k < list.row_start[end]; ++k)
        if (list.partner[k] >= end) out.push_back(list.partner[k]);
}

// Which grains a row of an earlier block lists, and for each the first
// block that does (which sums its prefix). The put-off grains ascending.
static void mark_listed_earlier(ThreadPool& pool, const NeighbourList& list, int n, ContactScratch& s) {
    pool.run_affine([&](int b) { find_crossing_partners(b, list, s); });
    s.listed_earlier.assign(n, 0);
    s.first_lister.resize(n);
    for (int b = 0; b < static_cast<int>(s.block.size()); ++b) {
        std::vector<std::int32_t>& prefixed = s.block[b].prefixed;
        prefixed.clear();
        for (const std::int32_t j : s.block[b].crossing)
            if (!s.listed_earlier[j]) {
                s.listed_earlier[j] = 1;
                s.first_lister[j] = b;
                prefixed.push_back(j);
            }
    }
    s.put_off_grains.clear();
    for (int j = 0; j < n; ++j)
        if (s.listed_earlier[j]) s.put_off_grains.push_back(j);
    for (auto* v : {&s.prefix_fx, &s.prefix_fz, &s.prefix_torque}) v->resize(n);
}

// Pass 2 of the chunk of rows [first, last) (its pairs from k0, their
// forces in cfx, cfz, cft) in block b, whose rows end at `end`: the serial
// pass 2, except for put-off grains (a later block's grain, or one an
// earlier block lists): a pair with a partner whose prefix this block sums
// goes to that prefix, any other such pair to pairs_out, and a put-off
// row's own sum to rows_out. Returns the ends of the two.
// Not inlined, for the parameters' __restrict (as pair_force_columns).
struct PutOffEnds {
    PutOffForce *pairs, *rows;
};
struct Prefixes {
    double *fx, *fz, *torque;
};
__attribute__((noinline)) static PutOffEnds add_chunk_forces(
    int b, int first, int last, int k0, int end, const std::int32_t* __restrict row_start,
    const std::int32_t* __restrict partner, const std::uint8_t* __restrict listed_earlier,
    const std::int32_t* __restrict first_lister, const double* __restrict radius, const double* __restrict cfx,
    const double* __restrict cfz, const double* __restrict cft, double* __restrict fx, double* __restrict fz,
    double* __restrict torque, Prefixes prefix, PutOffForce* __restrict pairs_out,
    PutOffForce* __restrict rows_out) {
    for (int i = first; i < last; ++i) {
        const double ri = radius[i];
        double fxi = 0.0, fzi = 0.0, ti = 0.0;
        for (int k = row_start[i]; k < row_start[i + 1]; ++k) {
            const int j = partner[k], q = k - k0;
            fxi += cfx[q];
            fzi += cfz[q];
            ti = minus_product(ti, ri, cft[q]);
            if (j < end && !listed_earlier[j]) {
                fx[j] -= cfx[q];
                fz[j] -= cfz[q];
                torque[j] = minus_product(torque[j], radius[j], cft[q]);
            } else if (j >= end && first_lister[j] == b) {
                prefix.fx[j] -= cfx[q];
                prefix.fz[j] -= cfz[q];
                prefix.torque[j] = minus_product(prefix.torque[j], radius[j], cft[q]);
            } else {
                *pairs_out++ = {j, cfx[q], cfz[q], cft[q]};
            }
        }
        if (listed_earlier[i]) {
            *rows_out++ = {i, fxi, fzi, ti};
        } else {
            fx[i] += fxi;
            fz[i] += fzi;
            torque[i] += ti;
        }
    }
    return {pairs_out, rows_out};
}

// Block b: pass 1 chunk by chunk, each chunk's forces added at once, as in
// the serial pass, to every grain whose sum is not put off. Writes only the
// forces of the block's own grains and the block's own put-off lists.
static void fused_block(int b, Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                        double dt, ContactScratch& s) {
    const auto started = std::chrono::steady_clock::now();
    const int n = g.size(), start = s.block_rows[b], end = s.block_rows[b + 1];
    const std::int32_t* row_start = list.row_start.data();
    std::fill(g.fx.begin() + start, g.fx.begin() + end, 0.0);
    std::fill(g.fz.begin() + start, g.fz.begin() + end, 0.0);
    std::fill(g.torque.begin() + start, g.torque.begin() + end, 0.0);
    // At most one entry per pair and per row of the block.
    ContactScratch::Block& out = s.block[b];
    const int pairs = row_start[end] - row_start[start];
    if (static_cast<int>(out.put_off_pairs.size()) < pairs) out.put_off_pairs.resize(pairs);
    if (static_cast<int>(out.put_off_rows.size()) < end - start) out.put_off_rows.resize(end - start);
    PutOffEnds ends{out.put_off_pairs.data(), out.put_off_rows.data()};
    const Prefixes prefix{s.prefix_fx.data(), s.prefix_fz.data(), s.prefix_torque.data()};
    for (const std::int32_t j : out.prefixed) prefix.fx[j] = prefix.fz[j] = prefix.torque[j] = 0.0;

    static thread_local ChunkForces chunk;
    for (int first = start; first < end;) {
        const int last = chunk_end(row_start, first, n);
        chunk_pair_forces(first, last, g, list, law, box_length, dt, chunk);
        ends = add_chunk_forces(b, first, last, row_start[first], end, row_start, list.partner.data(),
                                s.listed_earlier.data(), s.first_lister.data(), g.radius.data(), chunk.fx.data(),
                                chunk.fz.data(), chunk.ft.data(), g.fx.data(), g.fz.data(), g.torque.data(), prefix,
                                ends.pairs, ends.rows);
        first = last;
    }
    out.pairs = static_cast<int>(ends.pairs - out.put_off_pairs.data());
    out.rows = static_cast<int>(ends.rows - out.put_off_rows.data());
    out.busy_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    out.busy_pairs += pairs;
}

// The put-off sums of grains [begin, end), whose forces pass 1 left at 0:
// the serial pass 2's additions in its order, from the prefix on: −f of
// every recorded pair by ascending row (the blocks in order, each record in
// row order), then the row's own sum.
static void add_put_off(int begin, int end, Grains& g, const ContactScratch& s) {
    auto j_at = std::lower_bound(s.put_off_grains.begin(), s.put_off_grains.end(), begin);
    for (; j_at != s.put_off_grains.end() && *j_at < end; ++j_at) {
        g.fx[*j_at] = s.prefix_fx[*j_at];
        g.fz[*j_at] = s.prefix_fz[*j_at];
        g.torque[*j_at] = s.prefix_torque[*j_at];
    }
    const int blocks = static_cast<int>(s.block.size());
    for (int b = 0; b < blocks && s.block_rows[b] < end; ++b)
        for (const PutOffForce& f : s.block[b].pair_forces())
            if (f.grain >= begin && f.grain < end) {
                g.fx[f.grain] -= f.fx;
                g.fz[f.grain] -= f.fz;
                g.torque[f.grain] = minus_product(g.torque[f.grain], g.radius[f.grain], f.ft);
            }
    for (int b = 0; b < blocks && s.block_rows[b] < end; ++b) {
        if (s.block_rows[b + 1] <= begin) continue;
        for (const PutOffForce& f : s.block[b].row_sums())
            if (f.grain >= begin && f.grain < end) {
                g.fx[f.grain] += f.fx;
                g.fz[f.grain] += f.fz;
                g.torque[f.grain] += f.ft;
            }
    }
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

// The serial pass 2's `ti -= ri·f_t` and `torque[j] -= r_j·f_t` are each
// contracted into one fused multiply-add; written plainly in the loops above
// GCC may round the products apart, which changes the bits: hence
// minus_product.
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
        mark_listed_earlier(pool, list, n, s);
    }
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
