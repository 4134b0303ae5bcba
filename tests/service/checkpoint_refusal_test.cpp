// Restore refuses what it must not continue from — a damaged file, another
// scene, the same scene under another fluid model, settings beyond a Stream
// command's bounds — and a refused restore leaves the server as it was: same
// state, same step, still stepping exactly as a server that never saw it.
#include <fstream>
#include <random>
#include <string>

#include "core/preparation/packing.h"
#include "io/state_file.h"
#include "io/state_records.h"
#include "service_fixture.h"

namespace gouge::service {
namespace {
using testing::request;
using testing::run_steps;

std::string read_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void write_bytes(const std::string& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

v1::Reply restore(Processor& p, const std::string& name) {
    v1::Request r = request();
    r.mutable_restore()->set_path(name);
    return p.handle(r);
}

TEST(CheckpointRefusal, DamagedFilesAreRefusedAndChangeNothing) {
    Outputs none;
    const ServiceInfo info = testing::with_data_dir();
    Processor live(testing::small_world(), none, info);
    Processor twin(testing::small_world(), none, info);  // never offered a bad file
    run_steps(live, 200);
    run_steps(twin, 200);
    const std::string base = testing::temp_name("refusal-base.state");
    v1::Request checkpoint = request();
    checkpoint.mutable_checkpoint()->set_path(base);
    ASSERT_TRUE(live.handle(checkpoint).ok());
    const std::string good = read_bytes(testing::temp_path("refusal-base.state"));
    const std::uint64_t hash = live.world().state_hash();

    std::mt19937_64 rng(7);
    std::uniform_int_distribution<std::size_t> bit(0, good.size() * 8 - 1);
    const std::string damaged = testing::temp_name("refusal-damaged.state");
    for (int k = 0; k < 120; ++k) {
        std::string bad = good;
        if (k % 3 == 2) {
            bad.resize(bit(rng) / 8);  // a truncation
        } else {
            const std::size_t b = bit(rng);
            bad[b / 8] = static_cast<char>(bad[b / 8] ^ (1 << (b % 8)));
        }
        write_bytes(testing::temp_path("refusal-damaged.state"), bad);
        const v1::Reply reply = restore(live, damaged);
        ASSERT_FALSE(reply.ok()) << "damaged checkpoint " << k << " was accepted";
        EXPECT_EQ(reply.error().code(), "io_error");
        EXPECT_EQ(reply.error().field(), "restore.path");
        EXPECT_EQ(reply.error().value(), damaged);
        ASSERT_EQ(live.world().state_hash(), hash);
        ASSERT_EQ(live.world().step_count(), 200);
    }
    // Alive and unchanged: it steps on exactly as the twin does.
    v1::Request query = request();
    query.mutable_query();
    EXPECT_TRUE(live.handle(query).ok());
    run_steps(live, 300);
    run_steps(twin, 300);
    EXPECT_EQ(live.world().state_hash(), twin.world().state_hash());
    // And the good file still restores.
    const v1::Reply back = restore(live, base);
    ASSERT_TRUE(back.ok()) << back.error().message();
    EXPECT_EQ(back.restore().state_hash(), hash);
}

World world_of(const std::string& scene_json) {
    return prepare_layer(parse_scene(scene_json));
}

TEST(CheckpointRefusal, AnotherSceneIsRefusedByName) {
    Outputs none;
    Processor p(testing::small_world(), none, testing::with_data_dir());
    const std::uint64_t hash = p.world().state_hash();
    const std::string name = testing::temp_name("refusal-other-scene.state");
    save_state(testing::temp_path("refusal-other-scene.state"),
               world_of(R"({"name": "another-layer", "grains": {"interior": 200, "aspect": 2.0,
                            "seed": 5}, "integration": {"c_dt": 0.2}})"));
    const v1::Reply reply = restore(p, name);
    ASSERT_FALSE(reply.ok());
    EXPECT_EQ(reply.error().field(), "restore.path");
    EXPECT_NE(reply.error().message().find("holds scene 'another-layer'"), std::string::npos)
        << reply.error().message();
    EXPECT_NE(reply.error().message().find("runs scene 'service-test'"), std::string::npos)
        << reply.error().message();
    EXPECT_EQ(p.world().state_hash(), hash);
}

TEST(CheckpointRefusal, TheSameSceneWithAnotherFluidModelIsRefused) {
    Outputs none;
    Processor p(testing::small_world(), none, testing::with_data_dir());
    const std::uint64_t hash = p.world().state_hash();
    const std::string name = testing::temp_name("refusal-wet.state");
    save_state(testing::temp_path("refusal-wet.state"),
               world_of(R"({"name": "service-test", "grains": {"interior": 200, "aspect": 2.0,
                            "seed": 5}, "integration": {"c_dt": 0.2}, "fluid": {}})"));
    const v1::Reply reply = restore(p, name);
    ASSERT_FALSE(reply.ok());
    EXPECT_NE(reply.error().message().find("with fluid model coupled"), std::string::npos)
        << reply.error().message();
    EXPECT_NE(reply.error().message().find("fluid model none (dry)"), std::string::npos)
        << reply.error().message();
    EXPECT_EQ(p.world().state_hash(), hash);
    EXPECT_FALSE(p.world().scene().fluid.has_value());
}

// A cell grid can have as many rows as the wall rows of the same layer: the
// shapes agree, the meaning does not, so the form is compared by name.
TEST(CheckpointRefusal, TheSameSceneOnAnotherGridIsRefused) {
    const char* rows = R"({"name": "service-test", "grains": {"interior": 200, "aspect": 2.0, "seed": 5},
                           "integration": {"c_dt": 0.2}, "fluid": {"coupling": "compact", "grid": "wall_rows"}})";
    const char* cells = R"({"name": "service-test", "grains": {"interior": 200, "aspect": 2.0, "seed": 5},
                            "integration": {"c_dt": 0.2}, "fluid": {"coupling": "compact", "grid": "cells"}})";
    Outputs none;
    Processor p(world_of(rows), none, testing::with_data_dir());
    const std::uint64_t hash = p.world().state_hash();
    const std::string name = testing::temp_name("refusal-cells.state");
    save_state(testing::temp_path("refusal-cells.state"), world_of(cells));
    const v1::Reply reply = restore(p, name);
    ASSERT_FALSE(reply.ok());
    EXPECT_NE(reply.error().message().find("compact coupling on cells"), std::string::npos)
        << reply.error().message();
    EXPECT_NE(reply.error().message().find("compact coupling on wall rows"), std::string::npos)
        << reply.error().message();
    EXPECT_EQ(p.world().state_hash(), hash);
}

TEST(CheckpointRefusal, SettingsBeyondTheStreamBoundsAreRefused) {
    Outputs none;
    Processor p(testing::small_world(), none, testing::with_data_dir());
    const std::uint64_t hash = p.world().state_hash();
    v1::StreamRequest settings;
    settings.set_every(100);
    settings.set_record_every(100);
    settings.set_profile_bins(1000000000);
    const std::string name = testing::temp_name("refusal-settings.state");
    save_state(testing::temp_path("refusal-settings.state"), p.world(),
               {{"service.stream", settings.SerializeAsString()}});
    const v1::Reply reply = restore(p, name);
    ASSERT_FALSE(reply.ok());
    EXPECT_NE(reply.error().message().find("stream.profile_bins"), std::string::npos)
        << reply.error().message();
    EXPECT_EQ(p.world().state_hash(), hash);
    EXPECT_EQ(p.stream_settings().profile_bins, 20);
}

}  // namespace
}  // namespace gouge::service
