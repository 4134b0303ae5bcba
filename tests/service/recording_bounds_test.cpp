// Who may change the record, and by how much: Stream settings that change
// what the run file records, and recorded snapshots, need steer; every
// client-set cadence and size has a bound that keeps the recording under
// ~800 bytes a step (validate.h). What an observer may still do is kept.
#include "service/roles.h"
#include "service/validate.h"
#include "service_fixture.h"

namespace gouge::service {
namespace {
using testing::request;

v1::Request stream(long every, long record_every, long profile_every = 0, int bins = 0,
                   double slip = 0) {
    v1::Request r = request();
    v1::StreamRequest* s = r.mutable_stream();
    s->set_every(every);
    s->set_record_every(record_every);
    s->set_profile_every(profile_every);
    s->set_profile_bins(bins);
    s->set_slip_velocity(slip);
    return r;
}

TEST(RecordingBounds, WhatChangesTheRecordNeedsSteer) {
    EXPECT_EQ(role_needed(stream(0, 25)), Role::steer);
    EXPECT_EQ(role_needed(stream(0, 0, 100)), Role::steer);
    EXPECT_EQ(role_needed(stream(0, 0, 0, 20)), Role::steer);
    EXPECT_EQ(role_needed(stream(0, 0, 0, 0, 1e-3)), Role::steer);
    v1::Request recorded = request();
    recorded.mutable_snapshot()->set_record(true);
    EXPECT_EQ(role_needed(recorded), Role::steer);
    const auto e = check_role(recorded, Role::observe, "carol");
    ASSERT_TRUE(e);
    EXPECT_EQ(e->code(), "forbidden");
    EXPECT_NE(e->allowed().find("record: true adds to the run file"), std::string::npos) << e->allowed();
    const auto s = check_role(stream(0, 1000), Role::observe, "carol");
    ASSERT_TRUE(s);
    EXPECT_NE(s->allowed().find("role steer or above for stream"), std::string::npos) << s->allowed();
}

TEST(RecordingBounds, AnObserverStillSetsFramesAndTakesSnapshots) {
    v1::Request frames = stream(50, 0);
    frames.mutable_stream()->add_fields("observables");
    frames.mutable_stream()->add_fields("profiles");
    EXPECT_EQ(role_needed(frames), Role::observe);
    EXPECT_EQ(role_needed(stream(0, 0)), Role::observe);  // reading the settings
    v1::Request snapshot = request();
    snapshot.mutable_snapshot();
    EXPECT_EQ(role_needed(snapshot), Role::observe);
}

TEST(RecordingBounds, CadencesAndSizesAreBoundedNamingTheField) {
    Outputs none;
    Processor p(testing::small_world(), none);
    const StreamSettings before = p.stream_settings();
    const std::pair<v1::Request, const char*> refused[] = {
        {stream(0, 1), "stream.record_every"},
        {stream(0, 4), "stream.record_every"},
        {stream(0, 0, 1), "stream.profile_every"},
        {stream(0, 0, 0, 10000), "stream.profile_bins"},
        {stream(0, 0, 50, 100), "stream.profile_every"},  // more often than its bins
        {stream(0, 0, 10, 0), "stream.profile_every"},    // the bins in force: 20
    };
    for (const auto& [r, field] : refused) {
        const v1::Reply reply = p.handle(r);
        ASSERT_FALSE(reply.ok()) << field;
        EXPECT_EQ(reply.error().code(), "invalid_value");
        EXPECT_EQ(reply.error().field(), field);
        EXPECT_FALSE(reply.error().allowed().empty());
    }
    // Nothing changed by the refusals.
    EXPECT_EQ(p.stream_settings().record_every, before.record_every);
    EXPECT_EQ(p.stream_settings().profile_every, before.profile_every);
    EXPECT_EQ(p.stream_settings().profile_bins, before.profile_bins);
    // At the bounds, accepted.
    ASSERT_TRUE(p.handle(stream(0, kMinRecordEvery, 1000, kMaxRecordedProfileBins)).ok());
    EXPECT_EQ(p.stream_settings().record_every, kMinRecordEvery);
    EXPECT_EQ(p.stream_settings().profile_bins, kMaxRecordedProfileBins);
}

TEST(RecordingBounds, RecordedSnapshotsAreSpaced) {
    Outputs none;
    Processor p(testing::small_world(), none);
    auto snapshot = [&](bool record) {
        v1::Request r = request();
        r.mutable_snapshot()->set_record(record);
        return p.handle(r);
    };
    ASSERT_TRUE(snapshot(true).ok());
    const v1::Reply again = snapshot(true);
    ASSERT_FALSE(again.ok());
    EXPECT_EQ(again.error().code(), "state");
    EXPECT_EQ(again.error().field(), "snapshot.record");
    EXPECT_NE(again.error().allowed().find("one recorded snapshot per 100 steps"), std::string::npos)
        << again.error().allowed();
    EXPECT_TRUE(snapshot(false).ok());  // looking is not limited
    testing::run_steps(p, 99);
    EXPECT_FALSE(snapshot(true).ok());
    testing::run_steps(p, 1);
    EXPECT_TRUE(snapshot(true).ok());
}

}  // namespace
}  // namespace gouge::service
