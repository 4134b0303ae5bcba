// gouge-replay: replays a run file's journal on the run's initial layer and
// checks that every recorded series row comes out bit for bit. It is how
// crash safety is measured: a server killed at any moment must leave a file
// whose journal reproduces all the rows it kept.
//   gouge-replay --scene NAME|FILE RUN.h5 [--cache DIR] [--data-dir DIR]
// --scene and --cache as given to the server; --data-dir (default: the run
// file's folder) holds any checkpoints its journal restores. Exit 0 and a
// summary when every row matches; 1 naming the first row and column that
// differ; 2 on bad arguments.
#include <google/protobuf/stubs/logging.h>

#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>

#include "io/packing_cache.h"
#include "io/run_file.h"
#include "service/processor.h"
#include "service/protocol.h"
#include "service/replay.h"

namespace {
const char* kUsage = "usage: gouge-replay --scene NAME|FILE RUN.h5 [--cache DIR] [--data-dir DIR]\n";

}  // namespace

int main(int argc, char** argv) {
    using namespace gouge;
    std::string scene, run_file, cache = "build/cache", data_dir;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        auto value = [&]() -> std::string {
            if (k + 1 >= argc) {
                std::cerr << "gouge-replay: " << a << " needs a value\n" << kUsage;
                std::exit(2);
            }
            return argv[++k];
        };
        if (a == "--scene")
            scene = value();
        else if (a == "--cache")
            cache = value();
        else if (a == "--data-dir")
            data_dir = value();
        else if (!a.empty() && a[0] != '-' && run_file.empty())
            run_file = a;
        else {
            std::cerr << "gouge-replay: unexpected argument '" << a << "'\n" << kUsage;
            return 2;
        }
    }
    if (scene.empty() || run_file.empty()) {
        std::cerr << kUsage;
        return 2;
    }
    google::protobuf::SetLogHandler(nullptr);
    try {
        const std::vector<Observables> series = read_series(run_file);
        const std::vector<JournalRow> journal = read_journal(run_file);
        if (data_dir.empty()) data_dir = std::filesystem::absolute(run_file).parent_path().string();
        service::Outputs none;
        service::ServiceInfo info;
        info.data_dir = service::DataDir(data_dir);
        service::Processor processor(
            load_or_prepare(scene_from_argument(scene), cache, [](const std::string&) {}), none,
            info);
        const service::ReplayCheck check =
            service::replay_and_check(processor, series, journal, read_hashes(run_file));
        if (!check.problem.empty()) {
            std::cerr << "gouge-replay: " << check.problem << "\n";
            return 1;
        }
        std::cout << "replayed " << journal.size() << " journal rows (" << check.restores
                  << " restores) to step " << processor.world().step_count() << ": "
                  << check.rows << " series rows identical bit for bit, " << check.hashes
                  << " state hashes equal\n";
    } catch (const std::exception& e) {
        std::cerr << "gouge-replay: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
