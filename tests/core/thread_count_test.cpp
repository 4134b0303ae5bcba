// The step gives the same bits on any number of threads (docs/decisions.md,
// "Threads with the same answer"): state_hash after thousands of steps, from
// the same state, on 1, 2, 3 and 4 threads. Tolerance: none — the hash covers
// every bit of the dynamic state, so one ulp anywhere fails. 3 and 4 threads
// on a 2-core machine still test it: which thread does which part is not
// fixed, and the partitions differ from 1 and 2 threads.
#include <gtest/gtest.h>

#include <cstdio>
#include <set>
#include <stdexcept>
#include <thread>

#include "apps/threads_option.h"
#include "core/observe.h"
#include <nlohmann/json.hpp>

#include "core/preparation/packing.h"
#include "core/parallel/balanced_split.h"
#include "core/parallel/thread_pool.h"
#include "core/fluid/pore_fluid.h"
#include "test_support.h"

namespace gouge {
namespace {

// Runs `steps` from `state` on each thread count; all hashes must be equal.
void expect_same_hash_for_any_thread_count(const Scene& scene, const WorldState& state, long steps,
                                           const char* what) {
    std::uint64_t first = 0;
    for (int threads : {1, 2, 3, 4}) {
        World world(scene, state);
        world.set_threads(threads);
        ASSERT_EQ(world.threads(), threads);
        const long builds = world.neighbours().builds;
        world.run(steps);
        const std::uint64_t hash = world.state_hash();
        std::printf("[ measured ] %-20s %d thread(s): state_hash %016llx after %ld steps (%ld rebuilds)\n", what,
                    threads, static_cast<unsigned long long>(hash), steps, world.neighbours().builds - builds);
        if (threads == 1) {
            first = hash;
            // The rebuilds (and the re-sort) must be inside the compared run.
            // The sanitizer builds take a fifth of the steps, and their
            // trajectory (no -march=native, so other fused multiply-adds)
            // rebuilds less often: one rebuild is what they must see.
            const long at_least = test::sanitizer_build() ? 1 : 4;
            EXPECT_GE(world.neighbours().builds - builds, at_least) << "the run must rebuild the neighbour list";
        } else {
            EXPECT_EQ(hash, first) << what << " on " << threads << " threads";
        }
    }
}

// Loose layouts of the built-in layers compacting under sigma_n and sheared
// by tau: grains collide, walls move and the list is rebuilt every few steps.
// The sanitizer builds (5-15x slower) take fewer steps and skip 16k.
long steps_for(int grains) {
    if (test::sanitizer_build()) return grains > 2000 ? 300 : 1000;
    return 5000;
}

TEST(ThreadCount, Dry1kSameBits) {
    const Scene scene = parse_scene(*builtin_scene_json("dry-1k"));
    expect_same_hash_for_any_thread_count(scene, lay_out_layer(scene).export_state(), steps_for(1000), "dry-1k");
}

// 16k: the partitions of every loop differ most from the single thread's.
TEST(ThreadCount, Dry16kSameBits) {
    if (test::sanitizer_build()) GTEST_SKIP() << "16k is covered by the Release build";
    const Scene scene = parse_scene(*builtin_scene_json("dry-16k"));
    expect_same_hash_for_any_thread_count(scene, lay_out_layer(scene).export_state(), steps_for(16000),
                                          "dry-16k");
}

// The drag sub-cycled: a deposit and a serial reaction pass at every step.
TEST(ThreadCount, WetSubCycledDragSameBits) {
    nlohmann::json j = nlohmann::json::parse(*builtin_scene_json("wet-1k"));
    j["fluid"].update({{"coupling", "compact"}, {"grid", "cells"}, {"spacing", 1.0}, {"grain_drag", true}, {"n_f", 4}});
    const Scene scene = parse_scene(j.dump());
    expect_same_hash_for_any_thread_count(scene, lay_out_layer(scene).export_state(), steps_for(1000),
                                          "wet-1k sub-cycled drag");
}

// Wet, the fluid stepped every 4 DEM steps (conjugate gradients, held forces).
TEST(ThreadCount, Wet4kSameBits) {
    const Scene scene = parse_scene(*builtin_scene_json("wet-4k"));
    expect_same_hash_for_any_thread_count(scene, lay_out_layer(scene).export_state(), steps_for(4000), "wet-4k");
}

// The compact coupling on a 1 d̄ grid: its face deposit is one serial pass
// and its forces are per grain, so the bits do not depend on the split.
TEST(ThreadCount, WetCompactCouplingSameBits) {
    nlohmann::json j = nlohmann::json::parse(*builtin_scene_json("wet-1k"));
    j["fluid"]["coupling"] = "compact";
    j["fluid"]["spacing"] = 1.0;
    const Scene scene = parse_scene(j.dump());
    expect_same_hash_for_any_thread_count(scene, lay_out_layer(scene).export_state(), steps_for(1000),
                                          "wet-1k compact");
}

// One step of a setup-B loop on the demo's prepared wet layer (fluid every
// step: Jacobi sweeps): tau = 0.2·sigma_n and P_inj stepped up to 0.6·sigma_n.
TEST(ThreadCount, ShearedLoopStepSameBits) {
    const Scene scene = parse_scene(*builtin_scene_json("default-wet"));
    World prepared = prepare_layer(scene);
    Loads loads = prepared.loads();
    loads.tau = 0.2 * loads.sigma_n;
    loads.p_inj = 0.6 * loads.sigma_n;
    prepared.set_loads(loads);
    expect_same_hash_for_any_thread_count(scene, prepared.export_state(), test::sanitizer_build() ? 1000 : 5000,
                                          "loop step");
}

// observe() counts the touching pairs on the world's threads: the
// coordination, the rattler-free coordination and the rattler fraction must
// be the same numbers on any count (integer counts, joined in row order).
TEST(ThreadCount, ObservablesSameOnAnyThreadCount) {
    World world = prepare_layer(test::small_scene());  // at rest under sigma_n: contacts and rattlers
    world.run(100);
    const Observables one = observe(world);
    ASSERT_GT(one.coordination, 1.0) << "the layer must be in contact for the comparison to mean something";
    ASSERT_GT(one.rattler_fraction, 0.0);
    for (int threads : {2, 3, 4}) {
        world.set_threads(threads);
        const Observables o = observe(world);
        EXPECT_EQ(o.coordination, one.coordination) << threads << " threads";
        EXPECT_EQ(o.coordination_no_rattlers, one.coordination_no_rattlers) << threads << " threads";
        EXPECT_EQ(o.rattler_fraction, one.rattler_fraction) << threads << " threads";
        EXPECT_EQ(o.kinetic_energy, one.kinetic_energy) << threads << " threads";
    }
    std::printf("[ measured ] prepared layer: Z = %.6f, Z without rattlers %.6f, rattlers %.4f on 1-4 threads\n",
                one.coordination, one.coordination_no_rattlers, one.rattler_fraction);
}

TEST(ThreadCount, SceneValueIsHonoured) {
    for (int threads : {1, 2, 3}) {
        const Scene scene = parse_scene(R"({"grains": {"interior": 200}, "integration": {"threads": )" +
                                        std::to_string(threads) + "}}");
        EXPECT_EQ(scene.integration.threads, threads);
        EXPECT_EQ(lay_out_layer(scene).threads(), threads);
    }
    // Not given: the core uses one thread (programs choose their own default).
    EXPECT_EQ(lay_out_layer(test::small_scene()).threads(), 1);
    // Not part of the written scene (checkpoints, packings, run files).
    const Scene two = parse_scene(R"({"integration": {"threads": 2}})");
    EXPECT_EQ(scene_to_json(two).find("threads"), std::string::npos);
    EXPECT_EQ(parse_scene(scene_to_json(two)).integration.threads, 0);
}

TEST(ThreadPool, OneThreadRunsOnTheCaller) {
    ThreadPool pool(1);
    EXPECT_EQ(pool.size(), 1);
    std::set<std::thread::id> ran_on;
    pool.run(5, [&](int) { ran_on.insert(std::this_thread::get_id()); });
    EXPECT_EQ(ran_on, std::set<std::thread::id>{std::this_thread::get_id()});
}

TEST(ThreadPool, EveryPartExactlyOnce) {
    for (int threads : {2, 3, 4}) {
        ThreadPool pool(threads);
        for (int round = 0; round < 200; ++round) {
            const int parts = 1 + round % 37;
            std::vector<int> count(parts, 0);  // each part writes only its own entry
            pool.run(parts, [&](int p) { ++count[p]; });
            for (int p = 0; p < parts; ++p) ASSERT_EQ(count[p], 1) << "part " << p << " of " << parts;
        }
    }
}

TEST(ThreadPool, RangesCoverWithoutOverlap) {
    for (int n : {0, 1, 7, 8, 100, 1001})
        for (int parts : {1, 2, 3, 4, 9}) {
            int expected_begin = 0;
            for (int p = 0; p < parts; ++p) {
                int begin, end;
                range_of_part(n, parts, p, 8, begin, end);
                EXPECT_EQ(begin, expected_begin);
                EXPECT_LE(begin, end);
                if (end < n) {
                    EXPECT_EQ(end % 8, 0);
                }
                expected_begin = end;
            }
            EXPECT_EQ(expected_begin, n);
        }
}

// The ranges of the step's first loop cover [0, n) once, vector-aligned,
// and follow the measured times: a part that took twice as long as the
// other gets fewer elements at the next check, and equal times leave the
// shares where they are.
TEST(BalancedSplit, CoversOnceAndFollowsTheMeasuredTimes) {
    auto ranges = [](const BalancedSplit& split, int parts, int n) {
        std::vector<int> length;
        int expected_begin = 0;
        for (int p = 0; p < parts; ++p) {
            int begin, end;
            split.range(p, n, begin, end);
            EXPECT_EQ(begin, expected_begin);
            EXPECT_LE(begin, end);
            if (end < n) {
                EXPECT_EQ(end % 8, 0);
            }
            expected_begin = end;
            length.push_back(end - begin);
        }
        EXPECT_EQ(expected_begin, n);
        return length;
    };
    for (int n : {0, 7, 1000, 4000}) {
        BalancedSplit split;
        split.prepare(2);
        const std::vector<int> equal = ranges(split, 2, n);
        for (int loop = 0; loop < BalancedSplit::kLoopsPerCheck; ++loop) {
            split.record(0, 2e-6);
            split.record(1, 1e-6);
            split.loop_done();
        }
        const std::vector<int> moved = ranges(split, 2, n);
        if (n >= 1000) {
            EXPECT_LT(moved[0], equal[0]) << n;
        }
        for (int loop = 0; loop < BalancedSplit::kLoopsPerCheck; ++loop) {
            split.record(0, 1e-6);
            split.record(1, 1e-6);
            split.loop_done();
        }
        EXPECT_EQ(ranges(split, 2, n), moved) << n;
    }
    BalancedSplit three;
    three.prepare(3);
    ranges(three, 3, 1001);
}

// Work beside a parallel loop (the fluid step beside the contact pass): the
// prelude runs once, on the caller, every part still runs exactly once, and
// a prelude that throws lets the loop end before the error reaches the caller.
TEST(ThreadPool, PreludeBesideTheParts) {
    for (int threads : {1, 2, 3}) {
        ThreadPool pool(threads);
        for (int round = 0; round < 100; ++round) {
            std::vector<int> count(pool.size(), 0);
            int preludes = 0;
            std::thread::id prelude_thread;
            pool.run_affine_beside(
                [&] {
                    ++preludes;
                    prelude_thread = std::this_thread::get_id();
                },
                [&](int p) { ++count[p]; });
            ASSERT_EQ(preludes, 1);
            ASSERT_EQ(prelude_thread, std::this_thread::get_id());
            for (int p = 0; p < pool.size(); ++p) ASSERT_EQ(count[p], 1) << "part " << p;
        }
        std::vector<int> count(pool.size(), 0);
        EXPECT_THROW(pool.run_affine_beside([] { throw std::runtime_error("prelude"); }, [&](int p) { ++count[p]; }),
                     std::runtime_error);
        for (int p = 0; p < pool.size(); ++p) EXPECT_EQ(count[p], 1) << "part " << p << " after a throwing prelude";
    }
}

TEST(ThreadPool, RefusesCountsOutOfRange) {
    EXPECT_THROW(ThreadPool(0), std::invalid_argument);
    EXPECT_THROW(ThreadPool(ThreadPool::kMaxThreads + 1), std::invalid_argument);
}


// Without --threads or integration.threads, small layers run on one thread
// (two were measured slower there) and large ones on every CPU the process
// may use, not the machine's count.
TEST(ThreadCount, DefaultFollowsTheLayerSizeAndTheAllowedCpus) {
    const Scene small = parse_scene(R"({"grains": {"interior": 3999}})");
    const Scene large = parse_scene(R"({"grains": {"interior": 4000}})");
    const Scene asked = parse_scene(R"({"grains": {"interior": 3999}, "integration": {"threads": 3}})");
    const CpuBudget three{3, "test budget"}, one{1, "one CPU"};
    EXPECT_EQ(choose_threads(0, small, three).threads, 1);
    EXPECT_EQ(choose_threads(0, large, three).threads, 3);
    EXPECT_EQ(choose_threads(0, large, three).source, "test budget");
    EXPECT_EQ(choose_threads(0, large, one).threads, 1);
    EXPECT_EQ(choose_threads(0, asked, one).threads, 3);
    EXPECT_EQ(choose_threads(0, asked, one).source, "the scene's integration.threads");
    EXPECT_EQ(choose_threads(2, asked, one).threads, 2);  // the command line wins
    EXPECT_EQ(choose_threads(2, asked, one).source, "--threads");
    // This process's own budget is a count it may use.
    const CpuBudget mine = cpu_budget();
    EXPECT_GE(mine.cpus, 1);
    EXPECT_LE(mine.cpus, static_cast<int>(std::thread::hardware_concurrency()));
    EXPECT_FALSE(mine.source.empty());
}

}  // namespace
}  // namespace gouge
