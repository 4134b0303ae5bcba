// A run with a restore to an earlier step replays: the journal is taken in
// the order it was recorded among the series rows, not by step. Each series
// row and each recorded state hash comes out identical, and a checkpoint
// changed since the run is refused by name.
#include <filesystem>
#include <vector>

#include "io/run_file.h"
#include "service/replay.h"
#include "service_fixture.h"

namespace gouge::service {
namespace {
using testing::request;

// Series, journal and state hashes into a run file, as the recorder does
// (a hash at every row here; the server takes one per flush).
class FileOutputs : public Outputs {
  public:
    explicit FileOutputs(RunFile& file) : file_(file) {}
    void journal(JournalRow&& row) override { file_.append_journal({row}); }
    void series(const Observables& o) override { file_.append_series({o}); }
    bool wants_state_hash() const override { return true; }
    void state_hash(const HashRow& row) override { file_.append_hashes({row}); }

  private:
    RunFile& file_;
};

v1::Request named(const char* command, const std::string& path) {
    v1::Request r = request();
    if (std::string(command) == "checkpoint") r.mutable_checkpoint()->set_path(path);
    else r.mutable_restore()->set_path(path);
    return r;
}

class ReplayOrder : public ::testing::Test {
  protected:
    void SetUp() override {
        path_ = testing::temp_path("replay-order.h5");
        checkpoint_ = testing::temp_name("replay-order.state");
        const Scene& scene = testing::small_scene();
        RunFile file(path_, {scene.name, scene_to_json(scene), scene.units, scene.dt(), "test", 1,
                             false, ""},
                     RunFile::Existing::overwrite);
        FileOutputs outputs(file);
        Processor live(testing::small_world(), outputs, testing::with_data_dir());
        auto send = [&](const v1::Request& r) {
            const v1::Reply reply = live.handle(r);
            ASSERT_TRUE(reply.ok()) << reply.error().message();
        };
        v1::Request load = request();
        load.mutable_set_load()->set_tau(3e-4);
        send(load);
        testing::run_steps(live, 600);
        send(named("checkpoint", checkpoint_));
        testing::run_steps(live, 400);
        send(named("restore", checkpoint_));  // back from step 1000 to 600
        EXPECT_EQ(live.world().step_count(), 600);
        v1::Request other = request();
        other.mutable_set_load()->set_tau(1e-4);  // a different branch from 600
        send(other);
        testing::run_steps(live, 500);
        final_hash_ = live.world().state_hash();
        file.close();
    }

    std::string path_, checkpoint_;
    std::uint64_t final_hash_ = 0;
};

TEST_F(ReplayOrder, ARestoreToAnEarlierStepReplaysRowForRow) {
    const auto series = read_series(path_);
    const auto journal = read_journal(path_);
    const auto hashes = read_hashes(path_);
    ASSERT_EQ(series.size(), 15u);  // rows every 100 steps: 1..10, then 7..11
    EXPECT_EQ(series[10].step, 700);  // after the restore, steps go back
    Outputs none;
    Processor replayed(testing::small_world(), none, testing::with_data_dir());
    const ReplayCheck check = replay_and_check(replayed, series, journal, hashes);
    EXPECT_EQ(check.problem, "");
    EXPECT_EQ(check.rows, series.size());
    EXPECT_EQ(check.hashes, hashes.size());
    EXPECT_EQ(check.restores, 1u);
    EXPECT_EQ(replayed.world().state_hash(), final_hash_);
    // The journal knows the checkpoint's state.
    bool found = false;
    for (const JournalRow& row : journal)
        if (row.command == "restore") found = row.state_hash != 0 && row.series_rows == 10;
    EXPECT_TRUE(found);
}

TEST_F(ReplayOrder, ACheckpointChangedSinceIsRefusedByName) {
    // Another state under the checkpoint's name.
    Outputs none;
    Processor other(testing::small_world(), none, testing::with_data_dir());
    testing::run_steps(other, 650);
    ASSERT_TRUE(other.handle(named("checkpoint", checkpoint_)).ok());
    Processor replayed(testing::small_world(), none, testing::with_data_dir());
    const ReplayCheck check = replay_and_check(replayed, read_series(path_), read_journal(path_),
                                               read_hashes(path_));
    EXPECT_NE(check.problem.find("checkpoint " + checkpoint_ + " has changed since the run"),
              std::string::npos)
        << check.problem;
    EXPECT_EQ(check.rows, 10u);  // the rows before the restore matched
}

TEST_F(ReplayOrder, ADifferentStateIsFoundByItsHash) {
    auto hashes = read_hashes(path_);
    ASSERT_GT(hashes.size(), 3u);
    hashes[3].state_hash ^= 1;
    Outputs none;
    Processor replayed(testing::small_world(), none, testing::with_data_dir());
    const ReplayCheck check = replay_and_check(replayed, read_series(path_), read_journal(path_), hashes);
    EXPECT_NE(check.problem.find("state hash at step 400"), std::string::npos) << check.problem;
}

}  // namespace
}  // namespace gouge::service
