// Stream's snapshot_every: a recorded snapshot every N steps (as Snapshot
// with record: true), bounded by the spacing recorded snapshots already
// have, steering-only since it changes the record, and leaving the other
// stream settings alone.
#include <vector>

#include "service/roles.h"
#include "service/validate.h"
#include "service_fixture.h"

namespace gouge::service {
namespace {
using testing::request;

// Keeps the steps of the snapshots sent to the run file.
struct SnapshotSteps : Outputs {
    std::vector<long> steps;
    void snapshot(SnapshotColumns&& s) override {
        EXPECT_FALSE(s.id.empty());
        EXPECT_EQ(s.columns.count("x"), 1u);
        steps.push_back(s.step);
    }
};

v1::Request snapshot_every(long n) {
    v1::Request r = request();
    r.mutable_stream()->set_snapshot_every(n);
    return r;
}

TEST(SnapshotCadence, RecordsASnapshotEveryNSteps) {
    SnapshotSteps out;
    Processor p(testing::small_world(), out);
    const long n = 150;
    const v1::Reply set = p.handle(snapshot_every(n));
    ASSERT_TRUE(set.ok()) << set.error().message();
    EXPECT_EQ(set.stream().snapshot_every(), n);
    EXPECT_EQ(p.stream_settings().snapshot_every, n);
    const long start = p.world().step_count();
    testing::run_steps(p, 3 * n);
    std::vector<long> expected;
    for (long s = start + 1; s <= start + 3 * n; ++s)
        if (s % n == 0) expected.push_back(s);
    EXPECT_EQ(out.steps, expected);
    ASSERT_EQ(expected.size(), 3u);
    // 0 stops them.
    ASSERT_TRUE(p.handle(snapshot_every(0)).ok());
    testing::run_steps(p, 2 * n);
    EXPECT_EQ(out.steps.size(), 3u);
}

TEST(SnapshotCadence, ARecordedSnapshotKeepsClearOfTheCadence) {
    SnapshotSteps out;
    Processor p(testing::small_world(), out);
    const long start = p.world().step_count();
    const long n = 250;  // spacing 100: room for one asked between two due
    ASSERT_TRUE(p.handle(snapshot_every(n)).ok());
    auto record = [&] {
        v1::Request r = request();
        r.mutable_snapshot()->set_record(true);
        return p.handle(r);
    };
    // Run to 60 steps short of the next due: too close before it.
    long next_due = (start / n + 1) * n;
    if (next_due - start <= 60) next_due += n;
    testing::run_steps(p, next_due - 60 - start);
    v1::Reply refused = record();
    ASSERT_FALSE(refused.ok());
    EXPECT_EQ(refused.error().field(), "snapshot.record");
    EXPECT_NE(refused.error().allowed().find("step " + std::to_string(next_due)), std::string::npos)
        << refused.error().allowed();
    // Just after it: too close after it (the spacing rule Snapshot always had).
    testing::run_steps(p, 61);
    ASSERT_FALSE(record().ok());
    // Halfway between two due: accepted; the cadence goes on regardless.
    testing::run_steps(p, n / 2 - 1);
    ASSERT_TRUE(record().ok());
    testing::run_steps(p, n);
    const long asked = next_due + n / 2;
    EXPECT_EQ(out.steps, (std::vector<long>{next_due, asked, next_due + n}));
}

TEST(SnapshotCadence, NoSnapshotsUnlessAsked) {
    SnapshotSteps out;
    Processor p(testing::small_world(), out);
    EXPECT_EQ(p.stream_settings().snapshot_every, 0);
    testing::run_steps(p, 300);
    EXPECT_TRUE(out.steps.empty());
}

TEST(SnapshotCadence, AnObserverIsRefused) {
    for (long n : {200L, 0L}) {  // stopping them changes the record too
        const v1::Request r = snapshot_every(n);
        EXPECT_EQ(role_needed(r), Role::steer) << n;
        const auto e = check_role(r, Role::observe, "carol");
        ASSERT_TRUE(e) << n;
        EXPECT_EQ(e->code(), "forbidden");
        EXPECT_NE(e->allowed().find("snapshot_every"), std::string::npos) << e->allowed();
    }
    EXPECT_FALSE(check_role(snapshot_every(200), Role::steer, "bob"));
}

TEST(SnapshotCadence, OutOfBoundsIsRefusedNamingTheField) {
    Outputs none;
    Processor p(testing::small_world(), none);
    // 200 grains: one recorded snapshot per max(100, 200/4) = 100 steps.
    ASSERT_EQ(recorded_snapshot_spacing(p.world().grains().size()), 100);
    for (long n : {99L, 1L, -1L, kMaxSteps + 1}) {
        const v1::Reply reply = p.handle(snapshot_every(n));
        ASSERT_FALSE(reply.ok()) << n;
        EXPECT_EQ(reply.error().code(), "invalid_value");
        EXPECT_EQ(reply.error().field(), "stream.snapshot_every");
        EXPECT_EQ(reply.error().value(), std::to_string(n));
        EXPECT_NE(reply.error().allowed().find("100 to 2^40 steps"), std::string::npos)
            << reply.error().allowed();
    }
    EXPECT_EQ(p.stream_settings().snapshot_every, 0);
    ASSERT_TRUE(p.handle(snapshot_every(100)).ok());
    EXPECT_EQ(p.stream_settings().snapshot_every, 100);
}

TEST(SnapshotCadence, OtherStreamSettingsAreLeftAlone) {
    Outputs none;
    Processor p(testing::small_world(), none);
    v1::Request others = request();
    v1::StreamRequest* s = others.mutable_stream();
    s->set_every(7);
    s->set_record_every(25);
    s->set_profile_every(300);
    s->set_profile_bins(30);
    s->add_fields("observables");
    s->add_fields("profiles");
    ASSERT_TRUE(p.handle(others).ok());
    const StreamSettings before = p.stream_settings();
    const v1::Reply reply = p.handle(snapshot_every(500));
    ASSERT_TRUE(reply.ok());
    const StreamSettings& after = p.stream_settings();
    EXPECT_EQ(after.snapshot_every, 500);
    EXPECT_EQ(after.every, before.every);
    EXPECT_EQ(after.record_every, before.record_every);
    EXPECT_EQ(after.profile_every, before.profile_every);
    EXPECT_EQ(after.profile_bins, before.profile_bins);
    EXPECT_EQ(after.frame_profiles, before.frame_profiles);
    EXPECT_EQ(after.frame_contacts, before.frame_contacts);
    EXPECT_EQ(reply.stream().every(), 7);
    EXPECT_EQ(reply.stream().record_every(), 25);
    // And a Stream request without it keeps the cadence.
    ASSERT_TRUE(p.handle(others).ok());
    EXPECT_EQ(p.stream_settings().snapshot_every, 500);
}

TEST(SnapshotCadence, ACheckpointKeepsIt) {
    Outputs none;
    Processor p(testing::small_world(), none);
    ASSERT_TRUE(p.handle(snapshot_every(400)).ok());
    const std::string path = testing::temp_path("snapshot-cadence.state");
    p.save_checkpoint(path);
    Processor q(testing::small_world(), none);
    q.restore_checkpoint(path);
    EXPECT_EQ(q.stream_settings().snapshot_every, 400);
    std::remove(path.c_str());
}

}  // namespace
}  // namespace gouge::service
