// A wet world saved to a state file (with its fluid.* records) and loaded back
// continues bit for bit: same World::state_hash after N further steps.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/preparation/packing.h"
#include "core/fluid/pore_fluid.h"
#include "io/state_file.h"
#include "io/state_records.h"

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

// Copies a state file without the records whose names are in `drop` (the
// format: magic, then records of name length, name, element size, count, data).
// Writes `from` as a file of the version before checksums (magic GOUGEST1,
// no checksum record) would have been, without the records in `drop`.
void copy_without(const std::string& from, const std::string& to, const std::vector<std::string>& drop) {
    std::ifstream in(from, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream out(to, std::ios::binary | std::ios::trunc);
    out.write("GOUGEST1", 8);
    for (const StateRecord& r : decode_state_records(bytes, from)) {
        if (std::find(drop.begin(), drop.end(), r.name) != drop.end()) continue;
        const auto length = static_cast<std::uint32_t>(r.name.size());
        const std::uint64_t count = r.bytes.size() / r.element;
        out.write(reinterpret_cast<const char*>(&length), sizeof length);
        out.write(r.name.data(), length);
        out.write(reinterpret_cast<const char*>(&r.element), sizeof r.element);
        out.write(reinterpret_cast<const char*>(&count), sizeof count);
        out.write(r.bytes.data(), static_cast<std::streamsize>(r.bytes.size()));
    }
}

// A wet state file written before the held grain forces were saved (no
// fluid.grain_fx, fluid.grain_fz) still loads: the forces are computed afresh
// at the next step, from the saved pressure, so the run continues as a world
// whose held forces were dropped in memory does.
TEST(FluidStateFile, FileWithoutHeldForcesLoads) {
    const nlohmann::json j = {{"grains", {{"interior", 300}, {"seed", 5}}},
                              {"load", {{"sigma_n", 1e-3}, {"tau_over_sigma_n", 0.4}, {"p_inj", 0.3e-3}}},
                              {"fluid", {{"k_c", 1e-8}, {"n_f", 3}}}};
    const Scene scene = parse_scene(j.dump());
    World a = prepare_layer(scene);
    a.run(100);
    const auto dir = std::filesystem::temp_directory_path();
    const std::string full = (dir / "gouge_held_forces_full.state").string();
    const std::string old = (dir / "gouge_held_forces_old.state").string();
    save_state(full, a);
    copy_without(full, old, {"fluid.grain_fx", "fluid.grain_fz"});
    LoadedState loaded = load_state(old);
    std::remove(full.c_str());
    std::remove(old.c_str());
    EXPECT_TRUE(loaded.state.fluid.grain_fx.empty());
    EXPECT_EQ(loaded.state.fluid.pressure, a.export_state().fluid.pressure);
    WorldState dropped = a.export_state();
    dropped.fluid.grain_fx.clear();
    dropped.fluid.grain_fz.clear();
    World b(loaded.scene, std::move(loaded.state));
    World c(scene, std::move(dropped));
    b.run(50);
    c.run(50);
    EXPECT_EQ(b.state_hash(), c.state_hash());
    EXPECT_FALSE(b.export_state().fluid.grain_fx.empty());  // pushing again
}

}  // namespace
}  // namespace gouge
