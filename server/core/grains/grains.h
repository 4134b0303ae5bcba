#pragma once
// Grain state in structure-of-arrays form.
//
// Order: interior grains [0, n_interior), then the bottom wall row, then the
// top wall row. Interior grains are re-sorted by neighbour cell at every
// neighbour-list rebuild (memory locality); `id` keeps each grain's permanent
// number so outputs can be presented in a stable order.
//
// Hot record, touched every step: x z vx vz omega fx fz torque radius
// inv_mass inv_inertia theta = 12 doubles = 96 bytes per grain, plus x_ref z_ref
// (16 bytes) read by the rebuild check.
#include <cstdint>
#include <vector>

#include "core/fields.h"

namespace gouge {

enum class GrainKind : std::uint8_t { interior = 0, bottom_wall = 1, top_wall = 2 };

struct Grains : Fields<Grains> {
    // Kinematics (x along the fault, z across it; omega about the normal of the plane).
    std::vector<double> x, z, vx, vz, theta, omega;
    // Forces and torques of the current step.
    std::vector<double> fx, fz, torque;
    // Constant properties.
    std::vector<double> radius, mass, inv_mass, inv_inertia;
    // Positions at the last neighbour-list build (rebuild criterion).
    std::vector<double> x_ref, z_ref;
    std::vector<std::int32_t> id;
    std::vector<GrainKind> kind;

    int n_interior = 0;
    int n_bottom = 0;
    int n_top = 0;
    // How often permute_prefix re-sorted them: one who keeps values per
    // grain in their order can tell whether that order still holds.
    std::uint64_t resorts = 0;

    int size() const { return static_cast<int>(x.size()); }
    int bottom_begin() const { return n_interior; }
    int top_begin() const { return n_interior + n_bottom; }

    // Appends one grain of diameter d at (x, z), at rest.
    void add(GrainKind k, double diameter, double px, double pz);

    // Applies `order` (new index -> old index) to the first order.size() grains
    // (and counts a re-sort).
    void permute_prefix(const std::vector<std::int32_t>& order);

    // Every stored column by name (core/fields.h).
    template <class Self, class Visitor>
    static void visit_fields(Self& self, Visitor& visit) {
        visit("x", self.x); visit("z", self.z); visit("vx", self.vx); visit("vz", self.vz);
        visit("theta", self.theta); visit("omega", self.omega);
        visit("fx", self.fx); visit("fz", self.fz); visit("torque", self.torque);
        visit("radius", self.radius); visit("mass", self.mass); visit("inv_mass", self.inv_mass);
        visit("inv_inertia", self.inv_inertia); visit("x_ref", self.x_ref); visit("z_ref", self.z_ref);
        visit("id", self.id); visit("kind", self.kind);
    }
};

}  // namespace gouge
