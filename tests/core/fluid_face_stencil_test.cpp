// The compact coupling's face stencils (fluid_grid.h, FaceStencil), placed
// once where a grain is located and read by the faces' deposit, the force and
// the drag: the column loops that place them give, grain for grain and to the
// bit, the spans compact_faces.h defines, on both layouts and any spacing.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/fluid/compact_faces.h"
#include "core/fluid/fluid_grid.h"
#include "core/preparation/packing.h"
#include "test_support.h"

namespace gouge {
namespace {
using namespace compact_faces;

struct Expected {
    int face[4];
    double weight[4], upper;
};

Expected z_stencil(const FluidGrid& grid, const GrainStencils& s, int p) {
    const Place c = place_of(s, p, grid.nx);
    const Span z = z_faces(grid, s.across[p]);
    const int lower = z.lower * grid.nx, upper = lower + grid.nx;
    const double wu = z.upper_weight, wl = 1 - wu;
    return {{lower + c.i, lower + c.right, upper + c.i, upper + c.right},
            {wl * (1 - c.fx), wl * c.fx, wu * (1 - c.fx), wu * c.fx},
            wu};
}

Expected x_stencil(const FluidGrid& grid, const GrainStencils& s, int p) {
    const int nx = grid.nx;
    const Place c = place_of(s, p, nx);
    const Span x = x_faces(c.i + c.fx, nx);
    const int right = x.lower + 1 == nx ? 0 : x.lower + 1, row = c.j * nx, above = row + nx;
    const double xr = x.upper_weight, xl = 1 - xr;
    return {{row + x.lower, row + right, above + x.lower, above + right},
            {(1 - c.fz) * xl, (1 - c.fz) * xr, c.fz * xl, c.fz * xr},
            xr};
}

// Every grain's stencil against `expected`; the weights sum to one and the
// faces lie on the axis's `count` faces.
void check(const FaceStencil& on, const GrainStencils& s, const FluidGrid& grid, int count,
           Expected (*expected)(const FluidGrid&, const GrainStencils&, int)) {
    int wrong = 0;
    double worst_sum = 0.0;
    for (int p = 0; p < static_cast<int>(s.fx.size()); ++p) {
        const Expected e = expected(grid, s, p);
        double sum = 0.0;
        for (int c = 0; c < 4; ++c) {
            wrong += on.face[c][p] != e.face[c] || on.weight[c][p] != e.weight[c];
            wrong += on.face[c][p] < 0 || on.face[c][p] >= count;
            sum += on.weight[c][p];
        }
        wrong += on.upper[p] != e.upper;
        worst_sum = std::max(worst_sum, std::abs(sum - 1.0));
    }
    EXPECT_EQ(wrong, 0);
    EXPECT_LE(worst_sum, 4e-16) << "four weights of a bilinear split";  // rounding of three adds
}

TEST(FluidFaceStencil, ThePlacedFacesAreTheSpansOfTheDefinition) {
    World world = prepare_layer(parse_scene(
        nlohmann::json{{"name", "face-stencil"}, {"grains", {{"interior", 300}, {"seed", 3}}}}.dump()));
    const Grains& g = world.grains();
    const double z0 = bottom_face_z(g), height = top_face_z(world.top_wall()) - z0;
    for (GridLayout layout : {GridLayout::cells, GridLayout::wall_rows})
        for (double spacing : {1.0, 1.5, 2.0, 100.0}) {  // 100: one column, no x faces
            SCOPED_TRACE(testing::Message() << (layout == GridLayout::cells ? "cells" : "wall rows") << ", "
                                            << spacing << " d̄");
            const FluidGrid grid = FluidGrid::build(world.scene().box_length(), z0, height, spacing, layout);
            GrainStencils s;
            locate_grains(grid, g, s, nullptr, true);
            check(s.z_faces, s, grid, grid.nx * (grid.nz + 1), z_stencil);
            if (grid.nx > 1)
                check(s.x_faces, s, grid, grid.size(), x_stencil);
            else
                EXPECT_TRUE(s.x_faces.upper.empty());
            GrainStencils plain;
            locate_grains(grid, g, plain);
            EXPECT_TRUE(plain.z_faces.upper.empty()) << "the central coupling places no faces";
        }
}

}  // namespace
}  // namespace gouge
