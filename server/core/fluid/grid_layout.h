#pragma once
// Where a fluid grid's nodes lie (fluid_grid.h has the two layouts; the scene
// chooses with fluid.grid).
namespace gouge {

enum class GridLayout { cells, wall_rows };

}  // namespace gouge
