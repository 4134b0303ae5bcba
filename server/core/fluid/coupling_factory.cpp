#include "core/fluid/coupling_factory.h"

#include "core/fluid/drained_fluid.h"
#include "core/fluid/pore_fluid.h"
#include "core/fluid/undrained_fluid.h"

namespace gouge {

std::unique_ptr<Coupling> make_coupling(const Scene& scene, const Grains& grains, const TopWall& wall,
                                        double box_length, const FluidState& restored) {
    if (!scene.fluid) return nullptr;
    if (scene.fluid->drained()) return std::make_unique<DrainedFluid>();
    if (scene.fluid->undrained())
        return std::make_unique<UndrainedFluid>(scene, grains, wall, box_length, restored);
    return std::make_unique<PoreFluid>(scene, grains, wall, box_length, restored);
}

}  // namespace gouge
