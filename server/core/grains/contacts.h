#pragma once
// Contact forces of every listed pair, accumulated into the grains' force and
// torque columns (which this function zeroes first).
#include <functional>
#include <vector>

#include "core/grains/contact_law.h"
#include "core/grains/grains.h"
#include "core/grains/neighbours.h"

namespace gouge {

void compute_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                            double dt);

class ThreadPool;

// Per-pair and per-grain scratch of the threaded pass, kept between steps.
struct ContactScratch {
    std::vector<double> fcx, fcz, ft;                 // each pair's force on its row grain i
    std::vector<double> own_fx, own_fz, own_torque;   // each row's sum over its own pairs
    std::vector<std::int32_t> chunk_rows;             // first row of each chunk of pass 1 (then n)
    std::vector<std::int32_t> part_chunks;            // first chunk of each part of pass 1
    int chunk_pairs = -1;                             // pair count the chunks were made for
};

// The same forces, bit for bit, on the threads of `pool` (with one thread it
// is the function above). Pass 1 and each row's own sum run in parallel over
// blocks of rows; then every grain gathers its forces in the serial sum's
// order: first −f of the pairs where it is the partner (by ascending row),
// then its own row's sum. `after(begin, end)` runs on each range of grains
// once its forces are final, in the same parallel loop (damping, a kick).
void compute_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                            double dt, ThreadPool& pool, ContactScratch& scratch,
                            const std::function<void(int, int)>& after = {});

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
