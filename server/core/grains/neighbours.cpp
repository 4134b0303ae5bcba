#include "core/grains/neighbours.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "core/grains/integrate.h"
#include "core/parallel/thread_pool.h"

namespace gouge {

void index_pair_owners(NeighbourList& list) {
    static std::atomic<std::uint64_t> layouts{0};
    const int n = static_cast<int>(list.row_start.size()) - 1;
    list.owner.resize(list.partner.size());
    for (int i = 0; i < n; ++i)
        std::fill(list.owner.begin() + list.row_start[i], list.owner.begin() + list.row_start[i + 1], i);
    // A counting sort of the pairs by partner, stable in the pair index.
    list.incoming_start.assign(n + 1, 0);
    for (const std::int32_t j : list.partner) ++list.incoming_start[j + 1];
    for (int j = 0; j < n; ++j) list.incoming_start[j + 1] += list.incoming_start[j];
    list.incoming.resize(list.partner.size());
    std::vector<std::int32_t> next(list.incoming_start.begin(), list.incoming_start.end() - 1);
    for (int k = 0; k < list.pairs(); ++k) list.incoming[next[list.partner[k]]++] = k;
    list.layout_id = ++layouts;
}

bool NeighbourBuilder::needs_rebuild(const Grains& g) const {
    return max_displacement_squared(g.size(), box_length_, g.x.data(), g.z.data(), g.x_ref.data(),
                                    g.z_ref.data()) > rebuild_threshold();
}

void NeighbourBuilder::search_rows(const Grains& g, int begin, int end, int nx, int nz,
                                   std::vector<std::int32_t>& partners_out, std::vector<std::int32_t>& row_length) const {
    const double l = box_length_, inv_l = 1.0 / l;
    // Filled here, on this thread's stack, and swapped out at the end: the
    // parts' vectors sit side by side in one array, so appending to them in
    // place would have the threads write the same cache line (their ends)
    // at every pair, which made the search slower on two threads than on one.
    std::vector<std::int32_t> partners;
    partners.swap(partners_out);
    partners.clear();
    // The columns as local pointers: appending to `row` could otherwise
    // change them as far as the compiler knows, and it reloaded them from
    // the Grains for every candidate.
    const double* const x = g.x.data();
    const double* const z = g.z.data();
    const double* const radius = g.radius.data();
    const std::int32_t* const cell_start = cell_start_.data();
    const std::int32_t* const cell_items = cell_items_.data();
    const std::int32_t* const wall_start = cell_wall_start_.data();
    const int n_interior = g.n_interior;
    const double skin = skin_;
    // A row's candidates, kept without a branch: each is written at the end
    // and the end moves on only if it is a partner (which partner a grain
    // meets next is a coin toss, and mispredicting it cost more than the
    // distance itself).
    std::vector<std::int32_t> row(64);
    for (int i = begin; i < end; ++i) {
        // A wall grain's partners j > i would all be wall grains, and pairs
        // of two are never listed: its row is empty.
        if (i >= n_interior) {
            row_length[i] = 0;
            continue;
        }
        int found = 0;
        const int own = cell_of_[i];
        const int cz = own / nx, cx = own - cz * nx;
        const double xi = x[i], zi = z[i], ri = radius[i];
        auto scan = [&](int first, int last) {
            if (found + (last - first) > static_cast<int>(row.size())) row.resize(2 * (found + last - first));
            std::int32_t* const out = row.data();
            for (int s = first; s < last; ++s) {
                const int j = cell_items[s];
                const double dx = periodic_dx(xi - x[j], l, inv_l);
                const double dz = zi - z[j];
                const double reach = ri + radius[j] + skin;
                out[found] = j;
                found += dx * dx + dz * dz < reach * reach;
            }
        };
        // The candidates j > i of a cell, found without testing j > i: the
        // interior grains are sorted by cell, and a cell lists its interior
        // grains (consecutive indices) before its wall grains, which come
        // after every interior grain. So a later cell offers all its items,
        // an earlier one its wall grains only, and i's own cell the items
        // after i (about half the candidates of the 3×3 cells).
        const int after_i = cell_start[own] + (i - cell_items[cell_start[own]]) + 1;
        if (nx >= 3 && cx >= 1 && cx <= nx - 2) {
            // No wrap: the three cells of a row are one run of items.
            if (cz > 0)
                for (int c = own - nx - 1; c <= own - nx + 1; ++c) scan(wall_start[c], cell_start[c + 1]);
            scan(wall_start[own - 1], cell_start[own]);
            scan(after_i, cell_start[own + 2]);
            if (cz + 1 < nz) scan(cell_start[own + nx - 1], cell_start[own + nx + 2]);
        } else {
            // At the period's seam (or with fewer than three cells across,
            // where a neighbour cell would repeat), cell by cell.
            int seen[3] = {-1, -1, -1};
            for (int ox = -1; ox <= 1; ++ox) {
                const int ccx = cx + ox < 0 ? cx + ox + nx : cx + ox >= nx ? cx + ox - nx : cx + ox;
                if (std::find(seen, seen + 3, ccx) != seen + 3) continue;
                seen[ox + 1] = ccx;
                for (int ccz = std::max(cz - 1, 0); ccz <= std::min(cz + 1, nz - 1); ++ccz) {
                    const int c = ccz * nx + ccx;
                    scan(c > own ? cell_start[c] : c < own ? wall_start[c] : after_i, cell_start[c + 1]);
                }
            }
        }
        std::sort(row.begin(), row.begin() + found);
        partners.insert(partners.end(), row.begin(), row.begin() + found);
        row_length[i] = found;
    }
    partners.swap(partners_out);
}

void NeighbourBuilder::rebuild(Grains& g, NeighbourList& list, const ContactLaw& law, ThreadPool* pool) {
    const int n = g.size();
    const double l = box_length_;
    const double inv_l = 1.0 / l;

    // 1. Keep the old list (rows by the grains' order before this build) for
    // its springs.
    const bool had_list = list.row_start.size() == static_cast<std::size_t>(n) + 1;
    old_row_start_.swap(list.row_start);
    old_partner_.swap(list.partner);
    old_shear_.swap(list.shear);

    // 2. Cell grid: nx cells across the period, nz from the lowest to highest grain.
    for (int i = 0; i < g.n_interior; ++i) g.x[i] -= l * std::floor(g.x[i] * inv_l);
    const double cutoff_max = max_diameter_ + skin_;
    const int nx = std::max(1, static_cast<int>(std::floor(l / cutoff_max)));
    const double cell_w = l / nx;
    double z_lo = g.z[0], z_hi = g.z[0];
    for (int i = 0; i < n; ++i) {
        z_lo = std::min(z_lo, g.z[i]);
        z_hi = std::max(z_hi, g.z[i]);
    }
    const int nz = std::max(1, static_cast<int>(std::floor((z_hi - z_lo) / cell_w)) + 1);
    auto cell_index = [&](double px, double pz) {
        int cx = static_cast<int>(std::floor((px - l * std::floor(px * inv_l)) / cell_w));
        cx = std::min(std::max(cx, 0), nx - 1);
        int cz = static_cast<int>(std::floor((pz - z_lo) / cell_w));
        cz = std::min(std::max(cz, 0), nz - 1);
        return cz * nx + cx;
    };

    // 3. Re-sort interior grains by cell (counting sort keeps it stable and O(n)).
    const int cells = nx * nz;
    cell_of_.resize(n);
    for (int i = 0; i < n; ++i) cell_of_[i] = cell_index(g.x[i], g.z[i]);
    cell_start_.assign(cells + 1, 0);
    for (int i = 0; i < g.n_interior; ++i) ++cell_start_[cell_of_[i] + 1];
    for (int c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
    order_.resize(g.n_interior);
    {
        std::vector<std::int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
        for (int i = 0; i < g.n_interior; ++i) order_[fill[cell_of_[i]]++] = i;
    }
    g.permute_prefix(order_);
    for (int i = 0; i < n; ++i) cell_of_[i] = cell_index(g.x[i], g.z[i]);

    // 4. Cell membership of every grain (walls included).
    cell_start_.assign(cells + 1, 0);
    for (int i = 0; i < n; ++i) ++cell_start_[cell_of_[i] + 1];
    for (int c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
    cell_items_.resize(n);
    cell_wall_start_.resize(cells);
    {
        std::vector<std::int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
        for (int i = 0; i < g.n_interior; ++i) cell_items_[fill[cell_of_[i]]++] = i;
        // Each cell's wall grains follow its interior ones.
        std::copy(fill.begin(), fill.end(), cell_wall_start_.begin());
        for (int i = g.n_interior; i < n; ++i) cell_items_[fill[cell_of_[i]]++] = i;
    }

    // 5. Half list: for each i, partners j > i in the 3x3 cells around it.
    // Each part searches a contiguous run of rows; the runs are joined in row
    // order.
    const int parts = pool ? pool->size() : 1;
    part_partner_.resize(parts);
    std::vector<std::int32_t> row_length(n);
    auto part_rows = [n, parts](int part, int& begin, int& end) { range_of_part(n, parts, part, 1, begin, end); };
    auto search = [&](int part) {
        int begin, end;
        part_rows(part, begin, end);
        search_rows(g, begin, end, nx, nz, part_partner_[part], row_length);
    };
    if (pool) pool->run(parts, search);
    else search(0);
    list.row_start.assign(n + 1, 0);
    for (int i = 0; i < n; ++i) list.row_start[i + 1] = list.row_start[i] + row_length[i];
    list.partner.resize(list.row_start[n]);
    auto join = [&](int part) {
        int begin, end;
        part_rows(part, begin, end);
        std::copy(part_partner_[part].begin(), part_partner_[part].end(), list.partner.begin() + list.row_start[begin]);
    };
    if (pool) pool->run(parts, join);
    else join(0);

    // 6. Each pair's damping, from its reduced mass. Walls are rigid bodies
    // far heavier than a grain: a pair with a wall grain has the interior
    // grain's own mass (the row's; a wall grain's row is empty).
    list.shear.assign(list.partner.size(), 0.0);
    index_pair_owners(list);
    list.damping.resize(list.partner.size());
    {
        const double* const mass = g.mass.data();
        const std::int32_t* const owner = list.owner.data();
        const std::int32_t* const partner = list.partner.data();
        double* const damping = list.damping.data();
        const int n_interior = g.n_interior, pairs = list.pairs();
        // The law copied (the column could alias it, as far as the compiler
        // knows) and both masses taken, then one chosen, so that the loop
        // vectorises.
        const ContactLaw pair_law = law;
        for (int k = 0; k < pairs; ++k) {
            const double m_i = mass[owner[k]], m_j = mass[partner[k]];
            const double m_both = m_i * m_j / (m_i + m_j);
            damping[k] = pair_damping(pair_law, partner[k] >= n_interior ? m_i : m_both);
        }
    }

    // 7. Carry the springs over: each new pair's grains by their indices
    // before the re-sort (order_, walls unmoved), whose old row, the lower
    // one's, lists the other in ascending order if the pair was listed.
    if (had_list) {
        auto old_index = [&](int i) { return i < g.n_interior ? order_[i] : i; };
        auto carry = [&](int part) {
            int begin, end;
            part_rows(part, begin, end);
            for (int i = begin; i < end; ++i)
                for (int k = list.row_start[i]; k < list.row_start[i + 1]; ++k) {
                    const int a = old_index(i), b = old_index(list.partner[k]);
                    const int row = std::min(a, b), other = std::max(a, b);
                    const auto first = old_partner_.begin() + old_row_start_[row];
                    const auto last = old_partner_.begin() + old_row_start_[row + 1];
                    const auto at = std::find(first, last, other);
                    if (at != last) list.shear[k] = old_shear_[at - old_partner_.begin()];
                }
        };
        if (pool) pool->run(parts, carry);
        else carry(0);
    }

    for (int i = 0; i < n; ++i) {
        g.x_ref[i] = g.x[i];
        g.z_ref[i] = g.z[i];
    }
    ++list.builds;
}

}  // namespace gouge
