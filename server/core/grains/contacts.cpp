#include "core/grains/contacts.h"

#include <algorithm>
#include <cmath>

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
    static thread_local std::vector<double> chunk_fx, chunk_fz, chunk_ft;

    for (int first = 0; first < n;) {
        const int last = chunk_end(row_start, first, n);
        const int k0 = row_start[first], pairs = row_start[last] - k0;
        if (static_cast<int>(chunk_fx.size()) < pairs) {
            chunk_fx.resize(pairs);
            chunk_fz.resize(pairs);
            chunk_ft.resize(pairs);
        }
        pair_force_columns(pairs, box_length, dt, law.k_n, law.k_t, law.mu_g, g.x.data(), g.z.data(),
                           g.vx.data(), g.vz.data(), g.omega.data(), radius, list.owner.data() + k0,
                           partner + k0, list.damping.data() + k0, list.shear.data() + k0, chunk_fx.data(),
                           chunk_fz.data(), chunk_ft.data());
        const double* __restrict cfx = chunk_fx.data();
        const double* __restrict cfz = chunk_fz.data();
        const double* __restrict cft = chunk_ft.data();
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

// The serial pass 2's `ti -= ri·f_t` is contracted into one fused
// multiply-add; written plainly in the loops below GCC vectorises the products
// and rounds them apart, which changes the bits: hence minus_product.
// Chunks [first_chunk, last_chunk) of pass 1 into the whole-list columns of
// `s`, with each row's own sums (the serial pass 2's fxi, fzi, ti: from 0,
// in pair order). Each chunk is computed exactly as the serial pass computes
// it, into a chunk buffer, and copied out while it is in L1.
static void pass_one_chunks(int first_chunk, int last_chunk, Grains& g, NeighbourList& list,
                            const ContactLaw& law, double box_length, double dt, ContactScratch& s) {
    const std::int32_t* __restrict row_start = list.row_start.data();
    const double* __restrict radius = g.radius.data();
    static thread_local std::vector<double> chunk_fx, chunk_fz, chunk_ft;
    for (int c = first_chunk; c < last_chunk; ++c) {
        const int first = s.chunk_rows[c], last = s.chunk_rows[c + 1];
        const int k0 = row_start[first], pairs = row_start[last] - k0;
        if (static_cast<int>(chunk_fx.size()) < pairs) {
            chunk_fx.resize(pairs);
            chunk_fz.resize(pairs);
            chunk_ft.resize(pairs);
        }
        pair_force_columns(pairs, box_length, dt, law.k_n, law.k_t, law.mu_g, g.x.data(), g.z.data(),
                           g.vx.data(), g.vz.data(), g.omega.data(), radius, list.owner.data() + k0,
                           list.partner.data() + k0, list.damping.data() + k0, list.shear.data() + k0,
                           chunk_fx.data(), chunk_fz.data(), chunk_ft.data());
        std::copy(chunk_fx.begin(), chunk_fx.begin() + pairs, s.fcx.begin() + k0);
        std::copy(chunk_fz.begin(), chunk_fz.begin() + pairs, s.fcz.begin() + k0);
        std::copy(chunk_ft.begin(), chunk_ft.begin() + pairs, s.ft.begin() + k0);
        const double* __restrict cfx = chunk_fx.data();
        const double* __restrict cfz = chunk_fz.data();
        const double* __restrict cft = chunk_ft.data();
        for (int i = first; i < last; ++i) {
            const double ri = radius[i];
            double fxi = 0.0, fzi = 0.0, ti = 0.0;
            for (int k = row_start[i]; k < row_start[i + 1]; ++k) {
                fxi += cfx[k - k0];
                fzi += cfz[k - k0];
                ti = minus_product(ti, ri, cft[k - k0]);
            }
            s.own_fx[i] = fxi;
            s.own_fz[i] = fzi;
            s.own_torque[i] = ti;
        }
    }
}

// Grains [begin, end): the serial pass 2 adds to grain j, starting from 0,
// −f of every pair (i, j) in ascending row order (rows i < j come first), and
// then, at its own row, the row's sum: the same operations in the same order.
static void gather_grains(int begin, int end, Grains& g, const NeighbourList& list, const ContactScratch& s) {
    const std::int32_t* __restrict in_start = list.incoming_start.data();
    const std::int32_t* __restrict in_pair = list.incoming_pair.data();
    const double* __restrict cfx = s.fcx.data();
    const double* __restrict cfz = s.fcz.data();
    const double* __restrict cft = s.ft.data();
    for (int j = begin; j < end; ++j) {
        const double rj = g.radius[j];
        double fx = 0.0, fz = 0.0, torque = 0.0;
        for (int t = in_start[j]; t < in_start[j + 1]; ++t) {
            const int k = in_pair[t];
            fx -= cfx[k];
            fz -= cfz[k];
            torque = minus_product(torque, rj, cft[k]);
        }
        g.fx[j] = fx + s.own_fx[j];
        g.fz[j] = fz + s.own_fz[j];
        g.torque[j] = torque + s.own_torque[j];
    }
}

void compute_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                            double dt, ThreadPool& pool, ContactScratch& s,
                            const std::function<void(int, int)>& after) {
    const int n = g.size();
    if (pool.size() == 1) {
        compute_contact_forces(g, list, law, box_length, dt);
        if (after) after(0, n);
        return;
    }
    if (list.owner.size() != list.partner.size()) index_pair_owners(list);
    const int pairs = list.pairs();
    for (auto* v : {&s.fcx, &s.fcz, &s.ft}) v->resize(pairs);
    for (auto* v : {&s.own_fx, &s.own_fz, &s.own_torque}) v->resize(n);

    // The serial pass's chunks, once per list (the incoming index marks a new one).
    if (list.incoming_start.size() != static_cast<std::size_t>(n) + 1 || s.chunk_rows.empty() ||
        s.chunk_rows.back() != n || s.chunk_pairs != pairs) {
        index_incoming_pairs(list);
        s.chunk_rows.assign(1, 0);
        for (int first = 0; first < n;) s.chunk_rows.push_back(first = chunk_end(list.row_start.data(), first, n));
        s.chunk_pairs = pairs;
    }
    // Pass 1 in parts of whole chunks and about equal pair counts; a few parts
    // per thread balance a thread that another process slows down.
    const int chunks = static_cast<int>(s.chunk_rows.size()) - 1;
    const int parts = std::min(chunks, 4 * pool.size());
    s.part_chunks.resize(parts + 1);
    for (int p = 0, c = 0; p <= parts; ++p) {
        const long target = static_cast<long>(pairs) * p / parts;
        while (c < chunks && list.row_start[s.chunk_rows[c]] < target) ++c;
        s.part_chunks[p] = p == parts ? chunks : c;
    }
    pool.run(parts, [&](int p) {
        pass_one_chunks(s.part_chunks[p], s.part_chunks[p + 1], g, list, law, box_length, dt, s);
    });
    parallel_ranges(pool, n, [&](int begin, int end) {
        gather_grains(begin, end, g, list, s);
        if (after) after(begin, end);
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
