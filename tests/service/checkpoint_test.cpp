// A checkpoint holds the whole state: restoring and running on gives the same
// World::state_hash as running on without interruption, ramps included.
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

}  // namespace
}  // namespace gouge::service
