// A Restore replaces the world but not how the server runs it: the thread
// count the server chose (and Info reports with its source) stays.
#include <string>

#include "service_fixture.h"

namespace gouge::service {
namespace {
using testing::request;

TEST(RestoreThreads, TheServersThreadCountStays) {
    Outputs none;
    ServiceInfo info = testing::with_data_dir();
    info.threads_source = "--threads";
    World world = testing::small_world();
    world.set_threads(3);
    Processor p(std::move(world), none, info);
    v1::Request checkpoint = request();
    checkpoint.mutable_checkpoint()->set_path(testing::temp_name("threads.state"));
    ASSERT_TRUE(p.handle(checkpoint).ok());
    v1::Request restore = request();
    restore.mutable_restore()->set_path(testing::temp_name("threads.state"));
    const v1::Reply back = p.handle(restore);
    ASSERT_TRUE(back.ok()) << back.error().message();
    EXPECT_EQ(p.world().threads(), 3);
    v1::Request ask = request();
    ask.mutable_info();
    const v1::Reply i = p.handle(ask);
    EXPECT_EQ(i.info().threads(), 3);
    EXPECT_EQ(i.info().threads_source(), "--threads");
}

}  // namespace
}  // namespace gouge::service
