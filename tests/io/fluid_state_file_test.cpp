// A wet world saved to a state file (with its fluid.* records) and loaded back
// continues bit for bit: same World::state_hash after N further steps.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/packing.h"
#include "core/pore_fluid.h"
#include "io/state_file.h"

namespace gouge {
namespace {

TEST(FluidStateFile, RoundTripContinuesExactly) {
    const nlohmann::json j = {
        {"grains", {{"interior", 300}, {"seed", 5}}},
        {"load", {{"sigma_n", 1e-3}, {"tau_over_sigma_n", 0.4}, {"p_inj", 0.3e-3}}},
        {"fluid", {{"k_c", 1e-8}, {"n_f", 3}, {"p_initial", 0.1e-3}}}};
    const Scene scene = parse_scene(j.dump());
    World a = prepare_layer(scene);
    a.run(100);  // P away from uniform, and the fluid step in the middle of its n_f cycle
    ASSERT_NE(a.pore_fluid(), nullptr);
    const std::string path =
        (std::filesystem::temp_directory_path() / "gouge_fluid_state_file_test.state").string();
    save_state(path, a);
    LoadedState loaded = load_state(path);
    std::remove(path.c_str());
    EXPECT_EQ(loaded.state.fluid.pressure, a.export_state().fluid.pressure);
    EXPECT_EQ(loaded.state.fluid.nx, a.pore_fluid()->grid().nx);
    World b(loaded.scene, std::move(loaded.state));
    ASSERT_NE(b.pore_fluid(), nullptr);
    EXPECT_EQ(a.state_hash(), b.state_hash());
    a.run(250);
    b.run(250);
    EXPECT_EQ(a.state_hash(), b.state_hash());
    EXPECT_EQ(a.export_state().fluid.pressure, b.export_state().fluid.pressure);
}

}  // namespace
}  // namespace gouge
