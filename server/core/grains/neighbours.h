#pragma once
// Verlet neighbour list built through a cell list, periodic in x.
//
// A half list in CSR form: the partners of grain i (all j > i) are
// partner[row_start[i] .. row_start[i+1]). Each pair carries its tangential
// spring `shear` (the contact history) and its damping coefficient. The list
// holds every pair closer than r_i + r_j + skin and stays valid until some
// grain has moved more than skin/2 since the build. At a rebuild interior
// grains are re-sorted by cell and every spring is carried over to its pair.
// Pairs of two wall grains are never listed: walls are rigid.
#include <cstdint>
#include <vector>

#include "core/fields.h"

#include "core/grains/contact_law.h"
#include "core/grains/grains.h"

namespace gouge {

class ThreadPool;

struct NeighbourList : Fields<NeighbourList> {
    std::vector<std::int32_t> row_start;  // size n + 1
    std::vector<std::int32_t> partner;
    std::vector<double> shear;            // tangential spring xi [d̄]
    std::vector<double> damping;          // gamma_n·sqrt(k_n·m_ij)
    // owner[k]: the row i of pair k, derived from row_start (not stored): lets
    // the contact law run as one flat, vectorised loop over pairs.
    std::vector<std::int32_t> owner;
    // The transpose, derived with owner: the pairs that list grain j as a
    // partner are incoming[incoming_start[j] .. incoming_start[j+1]), in
    // ascending pair index (so by ascending row), which is the order in
    // which a loop over the rows adds their forces to j.
    std::vector<std::int32_t> incoming_start, incoming;
    // Names this layout of rows and partners, derived like owner: a number no
    // other call of index_pair_owners in the process gave (0: none yet), so
    // a cache derived from row_start and partner is valid while it is the
    // same (the threaded contact pass's blocks, contacts.cpp).
    std::uint64_t layout_id = 0;
    long builds = 0;

    int pairs() const { return static_cast<int>(partner.size()); }

    // Every stored column by name (core/fields.h).
    template <class Self, class Visitor>
    static void visit_fields(Self& self, Visitor& visit) {
        visit("row_start", self.row_start); visit("partner", self.partner);
        visit("shear", self.shear); visit("damping", self.damping);
    }
};

class NeighbourBuilder {
public:
    NeighbourBuilder(double box_length, double skin, double max_diameter)
        : box_length_(box_length), skin_(skin), max_diameter_(max_diameter) {}

    // True when some grain moved more than skin/2 since the last build.
    bool needs_rebuild(const Grains& g) const;

    // Re-sorts interior grains by cell, wraps them into [0, l), rebuilds the
    // list and carries every tangential spring over to its pair. `list` must
    // be the list of the grains in their current order (or empty). With a
    // pool, the rows are searched and the springs carried over in parallel:
    // a row's partners do not depend on who finds them, and the rows are
    // joined in row order, so the list is the same for any thread count.
    void rebuild(Grains& g, NeighbourList& list, const ContactLaw& law, ThreadPool* pool = nullptr);

    double skin() const { return skin_; }
    // A rebuild is due when the largest squared displacement exceeds this.
    double rebuild_threshold() const { return 0.25 * skin_ * skin_; }

private:
    // Rows [begin, end) of the half list into `partners`, each row's length
    // into row_length[i].
    void search_rows(const Grains& g, int begin, int end, int nx, int nz, std::vector<std::int32_t>& partners,
                     std::vector<std::int32_t>& row_length) const;

    double box_length_;
    double skin_;
    double max_diameter_;
    // Scratch kept between builds to avoid reallocation.
    std::vector<std::int32_t> cell_of_, cell_start_, cell_items_, order_;
    // cell_wall_start_[c]: where cell c's wall grains begin among its items.
    std::vector<std::int32_t> cell_wall_start_;
    // Per part of a parallel build: its rows' partners.
    std::vector<std::vector<std::int32_t>> part_partner_;
    // The list before the build, for its springs.
    std::vector<std::int32_t> old_row_start_, old_partner_;
    std::vector<double> old_shear_;
};

// Fills list.owner (the row of each pair) from row_start and gives the list
// a new layout_id. The builder does it at every build; compute_contact_forces
// does it when the sizes disagree (a list restored from a file).
void index_pair_owners(NeighbourList& list);

// Shortest periodic image of a separation along x.
inline double periodic_dx(double dx, double box_length, double inv_box_length) {
    return dx - box_length * std::nearbyint(dx * inv_box_length);
}

}  // namespace gouge
