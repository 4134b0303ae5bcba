#include "io/state_check.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "core/fluid/fluid_grid.h"

namespace gouge {

namespace {
// Grid nodes and grains beyond any layer this code can step in memory.
constexpr long kMaxGrains = 1L << 24;
constexpr long kMaxNodes = 1L << 24;

class Checker {
  public:
    explicit Checker(const std::string& shown) : shown_(shown) {}

    [[noreturn]] void fail(const std::string& what) const {
        throw std::runtime_error("state file " + shown_ + ": " + what);
    }
    template <class T>
    static std::string text(const T& v) {
        std::ostringstream s;
        s.precision(17);
        s << v;
        return s.str();
    }
    template <class T>
    void length(const std::string& record, const std::vector<T>& v, std::size_t expected,
                const std::string& because) const {
        if (v.size() != expected)
            fail("record '" + record + "' has " + std::to_string(v.size()) + " elements; " +
                 std::to_string(expected) + " expected (" + because + ")");
    }
    // Every element passes `ok`, else the first that does not is named.
    template <class T, class Ok>
    void each(const std::string& record, const std::vector<T>& v, Ok ok,
              const std::string& allowed) const {
        for (std::size_t k = 0; k < v.size(); ++k)
            if (!ok(v[k]))
                fail("record '" + record + "'[" + std::to_string(k) + "] = " + text(+v[k]) + ": " +
                     allowed);
    }
    template <class T, class Ok>
    void scalar(const std::string& record, const T& v, Ok ok, const std::string& allowed) const {
        if (!ok(v)) fail("record '" + record + "' = " + text(+v) + ": " + allowed);
    }

  private:
    const std::string& shown_;
};

bool finite(double v) { return std::isfinite(v); }
bool positive(double v) { return std::isfinite(v) && v > 0; }
bool non_negative(double v) { return std::isfinite(v) && v >= 0; }

void check_grains(const Checker& c, const Scene& scene, const Grains& g) {
    const int row = scene.wall_grains_per_row();
    c.scalar("grains.n_interior", g.n_interior, [&](int v) { return v == scene.grains.interior; },
             "the scene's grains.interior, " + std::to_string(scene.grains.interior));
    c.scalar("grains.n_bottom", g.n_bottom, [&](int v) { return v == row; },
             "the scene's wall row, " + std::to_string(row) + " grains");
    c.scalar("grains.n_top", g.n_top, [&](int v) { return v == row; },
             "the scene's wall row, " + std::to_string(row) + " grains");
    const long n = long(g.n_interior) + g.n_bottom + g.n_top;
    if (n > kMaxGrains) c.fail("the state has " + std::to_string(n) + " grains; at most " +
                               std::to_string(kMaxGrains) + " allowed");
    const std::size_t size = static_cast<std::size_t>(n);
    g.for_each_field([&](const char* name, const auto& column) {
        c.length(std::string("grains.") + name, column, size, "one per grain");
    });
    for (auto [name, column] : {std::pair{"x", &g.x}, {"z", &g.z}, {"vx", &g.vx}, {"vz", &g.vz},
                                {"theta", &g.theta}, {"omega", &g.omega}, {"fx", &g.fx},
                                {"fz", &g.fz}, {"torque", &g.torque}, {"x_ref", &g.x_ref},
                                {"z_ref", &g.z_ref}})
        c.each(std::string("grains.") + name, *column, finite, "a finite number");
    c.each("grains.radius", g.radius, positive, "a positive finite radius");
    c.each("grains.mass", g.mass, positive, "a positive finite mass");
    c.each("grains.inv_mass", g.inv_mass, non_negative, "a finite inverse mass >= 0");
    c.each("grains.inv_inertia", g.inv_inertia, non_negative, "a finite inverse inertia >= 0");
    // Positions far beyond the box would overflow the neighbour grid's cell
    // arithmetic.
    const double far = 1e9 * scene.box_length();
    c.each("grains.x", g.x, [&](double v) { return std::abs(v) <= far; },
           "within 1e9 box lengths of the origin");
    // Ids: a permutation of 0..n-1 (outputs and the fluid's held forces index by id).
    std::vector<char> seen(size, 0);
    for (std::size_t k = 0; k < size; ++k) {
        const std::int32_t id = g.id[k];
        if (id < 0 || static_cast<std::size_t>(id) >= size || seen[id])
            c.fail("record 'grains.id'[" + std::to_string(k) + "] = " + std::to_string(id) +
                   ": each of 0.." + std::to_string(n - 1) + " exactly once");
        seen[id] = 1;
    }
    for (std::size_t k = 0; k < size; ++k) {
        const GrainKind want = long(k) < g.n_interior                ? GrainKind::interior
                               : long(k) < g.n_interior + g.n_bottom ? GrainKind::bottom_wall
                                                                     : GrainKind::top_wall;
        if (g.kind[k] != want)
            c.fail("record 'grains.kind'[" + std::to_string(k) + "] = " +
                   std::to_string(static_cast<int>(g.kind[k])) + ": " +
                   std::to_string(static_cast<int>(want)) +
                   " (interior grains first, then the bottom row, then the top row)");
    }
    // The layer's thickness sizes the neighbour grid: no thicker than its
    // grains at a tenth of a close packing (and four rows of slack).
    if (size > 0) {
        double lo = g.z[0], hi = g.z[0];
        for (double z : g.z) lo = std::min(lo, z), hi = std::max(hi, z);
        const double d = scene.grains.d_max;
        const double limit = 10 * (g.n_interior * d * d / scene.box_length() + 4 * d);
        if (!(hi - lo <= limit))
            c.fail("records 'grains.z' span " + Checker::text(hi - lo) + " d̄; at most " +
                   Checker::text(limit) + " allowed for " + std::to_string(g.n_interior) +
                   " grains in a box " + Checker::text(scene.box_length()) + " long");
    }
}

void check_neighbours(const Checker& c, const NeighbourList& list, int n) {
    c.length("neighbours.row_start", list.row_start, static_cast<std::size_t>(n) + 1,
             "one per grain, plus one");
    const std::size_t pairs = list.partner.size();
    if (list.row_start.front() != 0)
        c.fail("record 'neighbours.row_start'[0] = " + std::to_string(list.row_start.front()) +
               ": 0");
    for (int i = 0; i < n; ++i)
        if (list.row_start[i + 1] < list.row_start[i])
            c.fail("record 'neighbours.row_start'[" + std::to_string(i + 1) + "] = " +
                   std::to_string(list.row_start[i + 1]) + ": at least the one before, " +
                   std::to_string(list.row_start[i]));
    if (static_cast<std::size_t>(list.row_start.back()) != pairs)
        c.fail("record 'neighbours.row_start'[" + std::to_string(n) + "] = " +
               std::to_string(list.row_start.back()) + ": the pair count, " + std::to_string(pairs));
    for (int i = 0; i < n; ++i)
        for (int k = list.row_start[i]; k < list.row_start[i + 1]; ++k)
            if (list.partner[k] < 0 || list.partner[k] >= n || list.partner[k] == i)
                c.fail("record 'neighbours.partner'[" + std::to_string(k) + "] = " +
                       std::to_string(list.partner[k]) + ": a grain index in [0, " +
                       std::to_string(n) + ") other than its row's, " + std::to_string(i));
    c.length("neighbours.shear", list.shear, pairs, "one per pair");
    c.length("neighbours.damping", list.damping, pairs, "one per pair");
    c.each("neighbours.shear", list.shear, finite, "a finite number");
    c.each("neighbours.damping", list.damping, non_negative, "a finite damping >= 0");
    c.scalar("neighbours.builds", list.builds, [](long v) { return v >= 0; }, ">= 0");
}

void check_wall(const Checker& c, const TopWall& w, int n_top) {
    c.length("wall.grain_dx", w.grain_dx, static_cast<std::size_t>(n_top), "one per top-row grain");
    c.length("wall.grain_dz", w.grain_dz, static_cast<std::size_t>(n_top), "one per top-row grain");
    c.each("wall.grain_dx", w.grain_dx, finite, "a finite number");
    c.each("wall.grain_dz", w.grain_dz, finite, "a finite number");
    for (auto [name, v] : {std::pair{"wall.x", w.x}, {"wall.z", w.z}, {"wall.vx", w.vx},
                           {"wall.vz", w.vz}, {"wall.fx", w.fx}, {"wall.fz", w.fz},
                           {"wall.contact_fx", w.contact_fx}, {"wall.contact_fz", w.contact_fz},
                           {"wall.fluid_fz", w.fluid_fz}})
        c.scalar(name, v, finite, "a finite number");
    c.scalar("wall.mass", w.mass, positive, "a positive finite mass");
}

void check_fluid(const Checker& c, const Scene& scene, const FluidState& f, int n) {
    if (!scene.fluid) {
        if (!f.empty() || f.nx || f.nz)
            c.fail("fluid records in a state of the dry scene '" + scene.name + "'");
        return;
    }
    if (f.empty()) return;  // a packing prepared dry: the fluid starts afresh
    const FluidSpec& spec = *scene.fluid;
    c.scalar("fluid.nx", f.nx, [](int v) { return v >= 1 && v <= kMaxNodes; },
             "1 to " + std::to_string(kMaxNodes));
    c.scalar("fluid.nz", f.nz, [](int v) { return v >= 1 && v <= kMaxNodes; },
             "1 to " + std::to_string(kMaxNodes));
    if (long(f.nx) * f.nz > kMaxNodes)
        c.fail("records 'fluid.nx' x 'fluid.nz' = " + std::to_string(long(f.nx) * f.nz) +
               " nodes; at most " + std::to_string(kMaxNodes));
    if (spec.undrained()) {
        if (f.nx != 1 || f.nz != 1)
            c.fail("records 'fluid.nx', 'fluid.nz' = " + std::to_string(f.nx) + ", " +
                   std::to_string(f.nz) + ": 1, 1 (the undrained model has one node)");
    } else if (!spec.drained()) {
        const int nx = FluidGrid::build(scene.box_length(), 0, 1, spec.spacing).nx;
        c.scalar("fluid.nx", f.nx, [&](int v) { return v == nx; },
                 std::to_string(nx) + " (the box length over the scene's fluid spacing)");
        c.scalar("fluid.nz", f.nz, [](int v) { return v >= 2; }, "at least 2 rows");
    }
    const std::size_t nodes = static_cast<std::size_t>(f.nx) * f.nz;
    c.length("fluid.pressure", f.pressure, nodes, "nx x nz nodes");
    c.length("fluid.porosity", f.porosity, nodes, "nx x nz nodes");
    c.length("fluid.porosity_2d", f.porosity_2d, nodes, "nx x nz nodes");
    c.each("fluid.pressure", f.pressure, finite, "a finite pressure");
    c.each("fluid.porosity", f.porosity, finite, "a finite porosity");
    c.each("fluid.porosity_2d", f.porosity_2d, finite, "a finite porosity");
    c.scalar("fluid.height", f.height, non_negative, "a finite height >= 0");
    if (!f.grain_fx.empty() || !f.grain_fz.empty()) {
        c.length("fluid.grain_fx", f.grain_fx, static_cast<std::size_t>(n), "none, or one per grain");
        c.length("fluid.grain_fz", f.grain_fz, static_cast<std::size_t>(n), "none, or one per grain");
        c.each("fluid.grain_fx", f.grain_fx, finite, "a finite force");
        c.each("fluid.grain_fz", f.grain_fz, finite, "a finite force");
    }
}
}  // namespace

void check_state(const Scene& scene, const WorldState& s, const std::string& shown) {
    const Checker c(shown);
    check_grains(c, scene, s.grains);
    const int n = s.grains.n_interior + s.grains.n_bottom + s.grains.n_top;
    check_neighbours(c, s.neighbours, n);
    check_wall(c, s.wall, s.grains.n_top);
    check_fluid(c, scene, s.fluid, n);
    c.scalar("step", s.step, [](long v) { return v >= 0; }, ">= 0");
    c.scalar("time", s.time, non_negative, "a finite time >= 0");
    c.scalar("reference_x", s.reference_x, finite, "a finite number");
    c.scalar("reference_z", s.reference_z, finite, "a finite number");
    c.scalar("loads.sigma_n", s.loads.sigma_n, positive, "a positive finite stress");
    c.scalar("loads.tau", s.loads.tau, finite, "a finite stress");
    c.scalar("loads.p_inj", s.loads.p_inj, finite, "a finite pressure");
}

}  // namespace gouge
