#pragma once
// Contact forces of every listed pair, summed into the grains' force and
// torque columns (which this function overwrites).
#include <cstdint>
#include <functional>
#include <vector>

#include "core/grains/contact_gather.h"
#include "core/grains/contact_law.h"
#include "core/grains/grains.h"
#include "core/grains/neighbours.h"

namespace gouge {

void compute_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                            double dt);

class ThreadPool;

// Scratch of the threaded pass, kept between steps (contacts.cpp).
struct ContactScratch {
    std::vector<std::int32_t> block_rows;          // first row of each thread's block (then n)
    std::vector<double> share;                     // each block's share of the pairs
    GatherPlan plan;                               // the chunks and the deferred grains (contact_gather.h)
    PairForces side;                               // the deferred grains' pair forces, until they are gathered
    // What each block's thread writes, a cache line apart from the others'.
    struct alignas(64) Block {
        PairForces ring;                           // its last chunks' pair forces
        double busy_seconds = 0.0;                 // pass 1's time since the shares were checked,
        long busy_pairs = 0;                       // and the pairs it computed
    };
    std::vector<Block> block;
    int passes_measured = 0;                       // passes since the shares were last checked
    bool sums_put_off = false;                     // the last pass was threaded: finish_contact_forces has work
};

// The same forces, bit for bit, on the threads of `pool` (with one thread it
// is the function above). Rows are split into one block per thread; each
// block's thread computes its pairs and gathers, as the serial pass does,
// the sum of every grain that only its own rows list. The few grains that
// rows of an earlier block also list get their sums afterwards, gathered
// the same way, in a second parallel loop over each thread's range of
// grains (affine_range). The step itself uses the two halves below.
void compute_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                            double dt, ThreadPool& pool, ContactScratch& scratch);

// The same pass in two halves, for a caller that joins the second to a loop
// of its own: start_contact_forces leaves every grain's force final except
// those of the put-off grains, which finish_contact_forces completes for
// grains [begin, end) (any split of the grains, each grain once; nothing to
// do after a one-thread pass). The scratch's side column must stay as it is
// until then.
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
