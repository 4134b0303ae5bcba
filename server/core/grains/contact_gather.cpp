#include "core/grains/contact_gather.h"

#include <algorithm>
#include <utility>

namespace gouge {

// The vectorised loop of the contact law rounds a chunk's last few pairs
// (its scalar remainder) differently from the rest, so a pair's bits depend
// on where its chunk starts and ends: every pass, on any number of threads,
// uses these chunks. (row_start ascends: the last row whose end is within
// kChunkPairs of the chunk's start is found by bisection.)
int chunk_end(const std::int32_t* row_start, int first, int n) {
    const std::int32_t* past = std::upper_bound(row_start + first + 1, row_start + n + 1,
                                                row_start[first] + GatherPlan::kChunkPairs);
    return std::max(first + 1, static_cast<int>(past - row_start) - 1);
}

void plan_chunks(const NeighbourList& list, GatherPlan& plan) {
    const int n = static_cast<int>(list.row_start.size()) - 1;
    plan.chunk_rows.assign(1, 0);
    for (int first = 0; first < n;) plan.chunk_rows.push_back(first = chunk_end(list.row_start.data(), first, n));
    plan.chunk_of_row.assign(n + 1, plan.chunks());
    for (int c = 0; c < plan.chunks(); ++c)
        std::fill(plan.chunk_of_row.begin() + plan.chunk_rows[c], plan.chunk_of_row.begin() + plan.chunk_rows[c + 1],
                  c);
    plan.incoming_slot.resize(list.incoming.size());
    for (std::size_t m = 0; m < list.incoming.size(); ++m) {
        const int q = list.incoming[m], c = plan.chunk_of_row[list.owner[q]];
        plan.incoming_slot[m] = plan.ring_base(c) + q - list.row_start[plan.chunk_rows[c]];
    }
    plan.layout_id = list.layout_id;
    plan.block_rows.clear();
}

void plan_deferred(const NeighbourList& list, const std::vector<std::int32_t>& block_rows, GatherPlan& plan) {
    const int n = static_cast<int>(list.row_start.size()) - 1;
    plan.deferred.assign(n, 0);
    plan.deferred_grains.clear();
    for (std::size_t b = 0; b + 1 < block_rows.size(); ++b)
        for (int j = block_rows[b]; j < block_rows[b + 1]; ++j) {
            const int first = list.incoming_start[j];
            if (first == list.incoming_start[j + 1]) continue;
            const int lister = list.owner[list.incoming[first]];  // the lowest row that lists j
            const bool far = plan.chunk_of_row[j] - plan.chunk_of_row[lister] >= plan.ring_chunks;
            if (far || lister < block_rows[b]) {
                plan.deferred[j] = 1;
                plan.deferred_grains.push_back(j);
            }
        }
    // Side slots in the order of each deferred grain's sum; the copies
    // sorted by pair, so that each chunk's are one range.
    const int deferred = static_cast<int>(plan.deferred_grains.size());
    plan.side_in.resize(deferred + 1);
    plan.side_row.resize(deferred);
    std::vector<std::pair<std::int32_t, std::int32_t>> copies;  // (pair, side slot)
    int slot = 0;
    for (int d = 0; d < deferred; ++d) {
        const int j = plan.deferred_grains[d];
        plan.side_in[d] = slot;
        for (int m = list.incoming_start[j]; m < list.incoming_start[j + 1]; ++m) copies.emplace_back(list.incoming[m], slot++);
        plan.side_row[d] = slot;
        for (int k = list.row_start[j]; k < list.row_start[j + 1]; ++k) copies.emplace_back(k, slot++);
    }
    plan.side_in[deferred] = slot;
    std::sort(copies.begin(), copies.end());
    const int chunks = plan.chunks();
    plan.copy_begin.assign(chunks + 1, static_cast<int>(copies.size()));
    plan.copy_from.resize(copies.size());
    plan.copy_to.resize(copies.size());
    std::size_t e = 0;
    for (int c = 0; c < chunks; ++c) {
        plan.copy_begin[c] = static_cast<int>(e);
        const int k0 = list.row_start[plan.chunk_rows[c]], k1 = list.row_start[plan.chunk_rows[c + 1]];
        for (; e < copies.size() && copies[e].first < k1; ++e) {
            plan.copy_from[e] = plan.ring_base(c) + copies[e].first - k0;
            plan.copy_to[e] = copies[e].second;
        }
    }
    plan.block_rows = block_rows;
}

}  // namespace gouge
