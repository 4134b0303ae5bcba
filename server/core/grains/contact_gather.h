#pragma once
// Where each pair's force waits between the contact law and the grains'
// sums (contacts.cpp).
//
// The contact pass computes the pairs' forces chunk by chunk (chunks of
// whole rows, at most kChunkPairs pairs) and then gathers each grain's sum
// in the order a loop over the rows would add it: from 0, −f of every pair
// that lists the grain (ascending row), then its own row's sum. A grain is
// listed by rows close to it (grains are sorted by cell), so its listing
// pairs lie in the last few chunks: each thread keeps the forces of its
// last ring_chunks chunks in a ring of chunk slots, which stays in the
// core's cache at any layer size, and gathers a grain right after the chunk
// of its own row.
//
// A grain that cannot be gathered there is *deferred*: one listed by a row
// more than ring_chunks chunks back (the bottom wall, which the first rows
// touch), or, on several threads, by a row of an earlier thread's block.
// The forces of a deferred grain's pairs are copied, as their chunks are
// done, into a side column in the order of its sum, and it is gathered
// from there once every chunk is done: the same additions in the same
// order, so the same bits.
#include <cstdint>
#include <vector>

#include "core/grains/neighbours.h"

namespace gouge {

// The force on the row grain of a pair (fx, fz) and its tangential part
// (ft), by slot.
struct PairForces {
    std::vector<double> fx, fz, ft;
    void fit(int slots) {
        if (static_cast<int>(fx.size()) >= slots) return;
        fx.resize(slots);
        fz.resize(slots);
        ft.resize(slots);
    }
};

struct GatherPlan {
    static constexpr int kChunkPairs = 512;
    // Chunks a ring holds: 16 (a few cell rows of a 64k layer, 196 KB a
    // thread); fewer only to test the deferred grains' path.
    int ring_chunks = 16;

    // Per list (plan_chunks):
    std::vector<std::int32_t> chunk_rows;     // first row of each chunk, then n
    std::vector<std::int32_t> chunk_of_row;   // the chunk of each row, then (row n) chunks()
    std::vector<std::int32_t> incoming_slot;  // per transposed entry (list.incoming): its pair's ring slot
    std::uint64_t layout_id = 0;              // the list's layout these were made for
    // Per list and split of the rows into blocks (plan_deferred):
    std::vector<std::int32_t> block_rows;     // the split they were made for
    std::vector<std::uint8_t> deferred;       // per grain
    std::vector<std::int32_t> deferred_grains;  // ascending
    // Deferred grain d's sum: side slots [side_in[d], side_row[d]) its
    // listing pairs, [side_row[d], side_in[d + 1]) its own row's.
    std::vector<std::int32_t> side_in, side_row;
    // What to copy to the side column as chunk c is done: entries
    // [copy_begin[c], copy_begin[c + 1]), each a ring slot and a side slot.
    std::vector<std::int32_t> copy_begin, copy_from, copy_to;

    int chunks() const { return static_cast<int>(chunk_rows.size()) - 1; }
    int ring_slots() const { return ring_chunks * kChunkPairs; }
    int ring_base(int chunk) const { return (chunk % ring_chunks) * kChunkPairs; }
};

// Rows [first, last) of the chunk that starts at `first`: at least one row,
// at most kChunkPairs pairs if more.
int chunk_end(const std::int32_t* row_start, int first, int n);

// The chunks and ring slots of a list (list.owner and the transpose must be
// current: index_pair_owners).
void plan_chunks(const NeighbourList& list, GatherPlan& plan);

// The deferred grains and their side slots for rows split into blocks at
// block_rows (0, ..., n; one block on one thread), after plan_chunks.
void plan_deferred(const NeighbourList& list, const std::vector<std::int32_t>& block_rows, GatherPlan& plan);

}  // namespace gouge
