// Bit-for-bit reproducibility: the same scene and seed give the same state,
// and a saved and restored state continues exactly as an uninterrupted run.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "core/preparation/packing.h"
#include "io/packing_cache.h"
#include "io/state_file.h"
#include "test_support.h"

namespace gouge {
namespace {

// The loose layout compacting under sigma_n and sheared by tau: walls move,
// grains collide and the neighbour list is rebuilt many times.
std::uint64_t hash_after(const Scene& scene, long steps) {
    World world = lay_out_layer(scene);
    world.run(steps);
    EXPECT_GT(world.neighbours().builds, 5);
    return world.state_hash();
}

long run_length() { return test::sanitizer_build() ? 2000 : 10000; }

// Per process: ctest may run tests in parallel.
std::string temporary_path(const std::string& name) {
    return (std::filesystem::temp_directory_path() / (name + "-" + std::to_string(::getpid())))
        .string();
}

TEST(Determinism, SameSceneSameSeedSameHash) {
    const Scene scene = test::small_scene();
    const std::uint64_t first = hash_after(scene, run_length());
    const std::uint64_t second = hash_after(scene, run_length());
    EXPECT_EQ(first, second);
    // The hash must see the state: another seed, or the same run one step
    // shorter, gives another hash.
    EXPECT_NE(first, hash_after(test::small_scene("{}", 300, 8), run_length()));
    EXPECT_NE(first, hash_after(scene, run_length() - 1));
}

TEST(Determinism, HashSeesEveryBit) {
    World world = lay_out_layer(test::small_scene());
    world.run(100);
    const std::uint64_t before = world.state_hash();
    // One ulp on one velocity of one grain.
    double& v = world.mutable_grains().vx[17];
    v = std::nextafter(v, 1.0);
    EXPECT_NE(world.state_hash(), before);
}

// The loose layout of `scene`, stepped on `threads` threads.
World layout_on_threads(const Scene& scene, int threads) {
    World world = lay_out_layer(scene);
    world.set_threads(threads);
    return world;
}

// The layers the step's put-off tail (World::step) must be invisible on:
// dry, and wet with the fluid's forces fresh every step (n_f = 1) or held
// between fluid steps (n_f = 4, kept in the grains' order and by id across
// the rebuilds' re-sorts), in either form of the coupling.
Scene tail_layer(const std::string& name) {
    if (name == "dry") return test::small_scene();
    nlohmann::json j = {{"grains", {{"interior", 300}, {"seed", 7}}}, {"fluid", {{"k_c", 1e-6}}}};
    if (name == "wet_held" || name == "wet_held_compact") j["fluid"]["n_f"] = 4;
    if (name == "wet_held_compact") j["fluid"]["coupling"] = "compact";
    if (name == "wet_subcycled_drag") {
        j["fluid"] = {{"k_c", 1e-6}, {"n_f", 4}, {"coupling", "compact"}, {"grid", "cells"}, {"grain_drag", true}};
    }
    return parse_scene(j.dump());
}

class StepTail : public ::testing::TestWithParam<const char*> {};

// A step leaves the end of its grains' update to the next step's first loop;
// reading the state in between completes it there and then. Either way
// every step must end in the same bits: here a reader after every step
// against none, on one and on two threads, through rebuilds.
TEST_P(StepTail, ReadingBetweenStepsChangesNothing) {
    const Scene scene = tail_layer(GetParam());
    const long steps = test::sanitizer_build() ? 600 : 3000;
    for (int threads : {1, 2}) {
        World read = layout_on_threads(scene, threads), unread = layout_on_threads(scene, threads);
        double checksum = 0.0;
        for (long k = 0; k < steps; ++k) {
            read.step();
            checksum += read.grains().vx[k % read.grains().n_interior];
        }
        unread.run(steps);
        EXPECT_TRUE(std::isfinite(checksum));
        EXPECT_GT(read.neighbours().builds, 5);
        EXPECT_EQ(read.state_hash(), unread.state_hash()) << threads << " thread(s)";
    }
}

// And what a reader sees between steps is the whole step: the velocities and
// forces of a step that finished its grains itself. A damping rate (which
// the step applies before its last loop, so it does not put that loop off)
// of 1e-300 makes such a step without changing it: each damping term is
// ~1e-303, below half an ulp of any force that is not exactly 0, and a grain
// with no force moves by ~1e-306 d̄/t0. Tolerance: 1e-12 of the largest
// value a column takes in the run, against 4e-2 (one thread) and 0.3 (two)
// measured on the dry layer with the completion left out of World::grains()
// (5e-2 on the wet ones).
TEST_P(StepTail, ReaderBetweenStepsSeesTheWholeStep) {
    const Scene scene = tail_layer(GetParam());
    const long steps = test::sanitizer_build() ? 300 : 1500;
    for (int threads : {1, 2}) {
        World put_off = layout_on_threads(scene, threads), whole = layout_on_threads(scene, threads);
        whole.set_damping(1e-300);
        // Per column, over the whole run: the largest difference and the largest value.
        double difference[5] = {0, 0, 0, 0, 0}, scale[5] = {0, 0, 0, 0, 0};
        for (long k = 0; k < steps; ++k) {
            put_off.step();
            whole.step();
            const Grains &a = put_off.grains(), &b = whole.grains();
            int c = 0;
            for (const auto column : {&Grains::vx, &Grains::vz, &Grains::omega, &Grains::fx, &Grains::fz}) {
                for (int i = 0; i < a.n_interior; ++i) {
                    scale[c] = std::max(scale[c], std::abs((b.*column)[i]));
                    difference[c] = std::max(difference[c], std::abs((a.*column)[i] - (b.*column)[i]));
                }
                ++c;
            }
        }
        EXPECT_GT(put_off.neighbours().builds, 2);
        double worst = 0.0;
        for (int c = 0; c < 5; ++c) worst = std::max(worst, difference[c] / scale[c]);
        std::printf("[ measured ] %s, %d thread(s): largest relative difference %.2e over %ld steps\n", GetParam(),
                    threads, worst, steps);
        EXPECT_LT(worst, 1e-12) << threads << " thread(s)";
    }
}

INSTANTIATE_TEST_SUITE_P(Layers, StepTail, ::testing::Values("dry", "wet_fresh", "wet_held", "wet_held_compact", "wet_subcycled_drag"),
                         [](const auto& info) { return std::string(info.param); });

TEST(Determinism, SaveLoadRoundTripContinuesIdentically) {
    const Scene scene = test::small_scene();
    World world = lay_out_layer(scene);
    const long before = run_length() / 2, after = run_length() / 2;
    world.run(before);
    const std::string path = temporary_path("gouge-roundtrip");
    save_state(path, world);
    const std::uint64_t saved_hash = world.state_hash();
    world.run(after);
    const std::uint64_t uninterrupted = world.state_hash();

    LoadedState loaded = load_state(path);
    std::filesystem::remove(path);
    EXPECT_EQ(scene_to_json(loaded.scene), scene_to_json(scene));
    World restored(loaded.scene, std::move(loaded.state));
    EXPECT_EQ(restored.state_hash(), saved_hash);
    EXPECT_EQ(restored.step_count(), before);
    restored.run(after);
    EXPECT_EQ(restored.state_hash(), uninterrupted);
    // Slip and dilation are measured from the same reference after a restore.
    EXPECT_EQ(restored.reference_x(), world.reference_x());
    EXPECT_EQ(restored.reference_z(), world.reference_z());
}

TEST(Determinism, ExportedStateContinuesIdentically) {
    // The in-memory path used by checkpoints: World(scene, export_state()).
    const Scene scene = test::small_scene();
    World world = lay_out_layer(scene);
    world.run(1000);
    World copy(scene, world.export_state());
    world.run(1000);
    copy.run(1000);
    EXPECT_EQ(copy.state_hash(), world.state_hash());
}

TEST(Determinism, CachedPackingEqualsFreshPreparation) {
    // The packing cache must hand back the prepared packing bit for bit.
    const Scene scene = test::small_scene();
    const std::filesystem::path dir = temporary_path("gouge-cache");
    std::filesystem::remove_all(dir);
    std::string log;
    World fresh =
        load_or_prepare(scene, dir.string(), [&](const std::string& line) { log += line + "\n"; });
    World cached =
        load_or_prepare(scene, dir.string(), [&](const std::string& line) { log += line + "\n"; });
    std::filesystem::remove_all(dir);
    EXPECT_NE(log.find("packing loaded"), std::string::npos) << log;
    EXPECT_EQ(cached.state_hash(), fresh.state_hash());
    fresh.run(1000);
    cached.run(1000);
    EXPECT_EQ(cached.state_hash(), fresh.state_hash());
}

}  // namespace
}  // namespace gouge
