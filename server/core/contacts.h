#pragma once
// Contact forces of every listed pair, accumulated into the grains' force and
// torque columns (which this function zeroes first).
#include "core/contact_law.h"
#include "core/grains.h"
#include "core/neighbours.h"

namespace gouge {

void compute_contact_forces(Grains& g, NeighbourList& list, const ContactLaw& law, double box_length,
                            double dt);

// Number of touching pairs per grain (overlap > 0), for the coordination number.
std::vector<int> contacts_per_grain(const Grains& g, const NeighbourList& list, double box_length);

}  // namespace gouge
