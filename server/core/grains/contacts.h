#pragma once
// Contact forces of every listed pair, accumulated into the grains' force and
// torque columns (which this function zeroes first).
#include <cstdint>
#include <functional>
#include <vector>

#include "core/grains/contact_law.h"
#include "core/grains/grains.h"
#include "core/grains/neighbours.h"

namespace gouge {

void compute_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                            double dt);

class ThreadPool;

// A force whose addition the threaded pass puts off and records: a pair's
// force on its row grain (`grain` its partner) or a row's own sum (`grain`
// the row).
struct PutOffForce {
    std::int32_t grain;
    double fx, fz, ft;  // ft: the tangential force (pairs) or the torque (row sums)
};

// Scratch of the threaded pass, kept between steps (contacts.cpp).
struct ContactScratch {
    std::vector<std::int32_t> chunk_rows;          // first row of each chunk of pass 1 (then n)
    std::vector<std::int32_t> block_rows;          // first row of each thread's block (then n)
    std::vector<double> share;                     // each block's share of the pairs
    std::vector<std::uint8_t> listed_earlier;      // per grain: a row of an earlier block lists it (put off)
    std::vector<std::int32_t> first_lister;        // per put-off grain: the first block that lists it
    std::vector<std::int32_t> put_off_grains;      // ascending
    std::vector<double> prefix_fx, prefix_fz, prefix_torque;  // per put-off grain: its first lister's terms
    // What each block's thread writes, a cache line apart from the others'.
    struct alignas(64) Block {
        std::vector<std::int32_t> crossing;        // partners beyond the block
        std::vector<std::int32_t> prefixed;        // the put-off grains whose prefix it sums
        std::vector<PutOffForce> put_off_pairs;    // the first `pairs` are this step's, in row order
        std::vector<PutOffForce> put_off_rows;     // the first `rows` are this step's, in row order
        int pairs = 0, rows = 0;
        double busy_seconds = 0.0;                 // pass 1's time since the shares were checked,
        long busy_pairs = 0;                       // and the pairs it computed
        struct Span {
            const PutOffForce *b, *e;
            const PutOffForce* begin() const { return b; }
            const PutOffForce* end() const { return e; }
        };
        Span pair_forces() const { return {put_off_pairs.data(), put_off_pairs.data() + pairs}; }
        Span row_sums() const { return {put_off_rows.data(), put_off_rows.data() + rows}; }
    };
    std::vector<Block> block;
    int passes_measured = 0;                       // passes since the shares were last checked
    std::uint64_t layout_id = 0;                   // NeighbourList::layout_id the blocks were made for
    bool sums_put_off = false;                     // the last pass was threaded: finish_contact_forces has work
};

// The same forces, bit for bit, on the threads of `pool` (with one thread it
// is the function above). Rows are split into one block per thread; each
// block's thread computes its pairs and adds them as the serial pass does to
// every grain that only its own rows touch. The few grains that rows of an
// earlier block also touch get their sums afterwards, in the serial order,
// in a second parallel loop over each thread's range of grains
// (affine_range). The step itself uses the two halves below.
void compute_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                            double dt, ThreadPool& pool, ContactScratch& scratch);

// The same pass in two halves, for a caller that joins the second to a loop
// of its own: start_contact_forces leaves every grain's force final except
// those of the put-off grains, which finish_contact_forces completes for
// grains [begin, end) (any split of the grains, each grain once; nothing to
// do after a one-thread pass). The scratch's records stay valid until the
// next start.
// `beside`, if given, runs on the calling thread while the
// other threads start on their blocks (ThreadPool::run_affine_beside):
// serial work that reads no force and does not use the pool.
void start_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length, double dt,
                          ThreadPool& pool, ContactScratch& scratch, const std::function<void()>& beside = {});
void finish_contact_forces(Grains& g, const ContactScratch& scratch, int begin, int end);
// Grains [begin, end) of thread `part` of `parts` among n: those of its
// block of the last threaded pass (ends rounded down to a multiple of 8),
// or an equal share before there is one. Elementwise loops of the step that
// use these ranges with ThreadPool::run_affine find their grains in the
// cache of the core that computed their forces.
void affine_range(const ContactScratch& scratch, int part, int parts, int n, int& begin, int& end);

// The force of every touching pair at the current state, for pictures of the
// force network: grains by permanent id, the normal force from the contact law
// (elastic + dashpot, never attractive) and the tangential force −k_t·xi of the
// stored spring [E·d̄²].
struct ContactForce {
    std::int32_t id_i, id_j;
    double normal, tangential;
};
std::vector<ContactForce> contact_forces(const Grains& g, const NeighbourList& list, const ContactLaw& law,
                                         double box_length);

// Number of touching pairs per grain (overlap > 0), for the coordination number.
std::vector<int> contacts_per_grain(const Grains& g, const NeighbourList& list, double box_length);

}  // namespace gouge
