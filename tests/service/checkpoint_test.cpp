// A checkpoint holds the whole state: restoring and running on gives the same
// World::state_hash as running on without interruption, ramps included.
#include <string>
#include <vector>

#include "io/state_file.h"
#include "service_fixture.h"

namespace gouge::service {
namespace {
using testing::request;
using testing::run_steps;

TEST(Checkpoint, RoundTripIsBitIdentical) {
    Outputs none;
    const ServiceInfo info = testing::with_data_dir();
    Processor live(testing::small_world(), none, info);
    v1::Request load = request();
    load.mutable_set_load()->set_tau(4e-4);
    load.mutable_set_load()->set_ramp(200.0);  // [t0]: the checkpoint lands mid-ramp
    ASSERT_TRUE(live.handle(load).ok());
    run_steps(live, 300);
    const std::string path = testing::temp_name("roundtrip.state");
    v1::Request checkpoint = request();
    checkpoint.mutable_checkpoint()->set_path(path);
    const v1::Reply saved = live.handle(checkpoint);
    ASSERT_TRUE(saved.ok()) << saved.error().message();
    EXPECT_EQ(saved.checkpoint().state_hash(), live.world().state_hash());
    run_steps(live, 1500);

    Processor restored(testing::small_world(), none, info);
    v1::Request restore = request();
    restore.mutable_restore()->set_path(path);
    const v1::Reply back = restored.handle(restore);
    ASSERT_TRUE(back.ok()) << back.error().message();
    EXPECT_EQ(back.step(), 300);
    EXPECT_EQ(back.restore().state_hash(), saved.checkpoint().state_hash());
    run_steps(restored, 1500);

    EXPECT_EQ(restored.world().step_count(), live.world().step_count());
    EXPECT_EQ(restored.world().state_hash(), live.world().state_hash());
    EXPECT_EQ(restored.world().loads().tau, live.world().loads().tau);
}

TEST(Checkpoint, CorruptFileIsRefused) {
    const std::string path = testing::temp_name("corrupt.state");
    {
        std::FILE* f = std::fopen(testing::temp_path("corrupt.state").c_str(), "wb");
        std::fputs("GOUGEST1 garbage garbage garbage", f);
        std::fclose(f);
    }
    Outputs none;
    Processor p(testing::small_world(), none, testing::with_data_dir());
    const std::uint64_t before = p.world().state_hash();
    v1::Request restore = request();
    restore.mutable_restore()->set_path(path);
    const v1::Reply reply = p.handle(restore);
    EXPECT_FALSE(reply.ok());
    EXPECT_EQ(reply.error().field(), "restore.path");
    EXPECT_EQ(reply.error().value(), path);
    EXPECT_EQ(p.world().state_hash(), before);
}

std::vector<std::string> fields_after_restore(const std::string& path) {
    Outputs none;
    Processor p(testing::small_world(), none, testing::with_data_dir());
    v1::Request restore = request();
    restore.mutable_restore()->set_path(path);
    EXPECT_TRUE(p.handle(restore).ok());
    return frame_fields(p.stream_settings());
}

// What frames carry is part of the stream settings a checkpoint keeps; a
// checkpoint from before frames could leave the coordination out had it in
// every frame, and restores that way.
TEST(Checkpoint, FrameFieldsAreKept) {
    Outputs none;
    Processor live(testing::small_world(), none, testing::with_data_dir());
    v1::Request stream = request();
    stream.mutable_stream()->add_fields("observables");
    stream.mutable_stream()->add_fields("profiles");
    ASSERT_TRUE(live.handle(stream).ok());
    const std::string path = testing::temp_name("fields.state");
    v1::Request checkpoint = request();
    checkpoint.mutable_checkpoint()->set_path(path);
    ASSERT_TRUE(live.handle(checkpoint).ok());
    EXPECT_EQ(fields_after_restore(path), (std::vector<std::string>{"observables", "profiles"}));

    v1::StreamRequest old_settings;
    old_settings.set_every(100);
    old_settings.set_record_every(100);
    old_settings.set_profile_every(-1);
    old_settings.set_profile_bins(20);
    old_settings.add_fields("observables");
    const std::string old_path = testing::temp_name("old-fields.state");
    save_state(testing::temp_path("old-fields.state"), live.world(),
               {{"service.stream", old_settings.SerializeAsString()}});
    EXPECT_EQ(fields_after_restore(old_path), (std::vector<std::string>{"observables", "contacts"}));
}

}  // namespace
}  // namespace gouge::service
