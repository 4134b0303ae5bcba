#pragma once
// Contact forces of every listed pair, accumulated into the grains' force and
// torque columns (which this function zeroes first).
#include "core/contact_law.h"
#include "core/grains.h"
#include "core/neighbours.h"

namespace gouge {

void compute_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                            double dt);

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
