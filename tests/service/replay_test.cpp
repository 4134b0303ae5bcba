// Replaying a run file's journal on its scene reproduces the run bit for bit,
// including runs that ended on a condition and load ramps.
#include "service/replay.h"

#include <vector>

#include "io/run_file.h"
#include "service_fixture.h"

namespace gouge::service {
namespace {
using testing::request;

// Journal and events straight into a run file, as the server's recorder does.
class FileOutputs : public Outputs {
  public:
    explicit FileOutputs(RunFile& file) : file_(file) {}
    void journal(JournalRow&& row) override { file_.append_journal({row}); }
    void series(const Observables& o) override { file_.append_series({o}); }

  private:
    RunFile& file_;
};

TEST(Replay, JournalReproducesTheRun) {
    const std::string path = testing::temp_path("replay.h5");
    const Scene& scene = testing::small_scene();
    std::uint64_t live_hash = 0;
    long final_step = 0;
    {
        RunFile file(path,
                     {scene.name, scene_to_json(scene), scene.units, scene.dt(), "test", 1, false, ""},
                     RunFile::Existing::overwrite);  // a scratch file of this test
        FileOutputs outputs(file);
        Processor live(testing::small_world(), outputs);
        auto send = [&](const v1::Request& r) {
            const v1::Reply reply = live.handle(r);
            EXPECT_TRUE(reply.ok()) << reply.error().message();
        };
        v1::Request query = request();
        query.mutable_query();
        send(query);
        testing::run_steps(live, 400);
        v1::Request ramp = request();
        ramp.mutable_set_load()->set_tau(6e-4);
        ramp.mutable_set_load()->set_ramp(30.0);
        send(ramp);
        // A run that ends on a condition: its length depends on the dynamics.
        v1::Request until = request();
        until.mutable_run()->add_until()->set_kind(v1::Condition::VELOCITY_ABOVE);
        until.mutable_run()->mutable_until(0)->set_threshold(1e-3);
        until.mutable_run()->set_max_duration(2000);
        send(until);
        // Commands arriving mid-run act at the step they are handled.
        for (int k = 0; k < 37; ++k) live.step();
        v1::Request mid = request();
        mid.mutable_set_load()->set_sigma_n(1.1e-3);
        send(mid);
        while (live.wants_to_step()) live.step();
        v1::Request down = request();
        down.mutable_set_load()->set_tau(1e-4);
        send(down);
        testing::run_steps(live, 700);
        live_hash = live.world().state_hash();
        final_step = live.world().step_count();
        file.close();
    }
    const std::vector<JournalRow> journal = read_journal(path);
    ASSERT_GE(journal.size(), 5u);
    // The opening query is a pure read: not journaled.
    EXPECT_EQ(journal[0].command, "run");
    EXPECT_EQ(journal[1].command, "set_load");
    EXPECT_EQ(journal[1].step, 400);

    Outputs none;
    Processor replayed(testing::small_world(), none);
    replay_journal(replayed, journal, final_step);
    EXPECT_EQ(replayed.world().step_count(), final_step);
    EXPECT_EQ(replayed.world().state_hash(), live_hash);
}

}  // namespace
}  // namespace gouge::service
