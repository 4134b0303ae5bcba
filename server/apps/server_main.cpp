// gouge-server: one simulated layer, driven over ZeroMQ (proto/gouge.proto).
//   gouge-server --scene NAME|FILE | --restore CHECKPOINT  [options]
// Prints the bound endpoints when ready; stops cleanly on SIGINT, SIGTERM or
// a Shutdown command (the run file is flushed and closed).
#include <google/protobuf/stubs/logging.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <sys/stat.h>

#include "core/fluid/model_choice.h"
#include "core/scene/accuracy_preset.h"
#include "io/packing_cache.h"
#include "io/run_file_keep.h"
#include "io/state_file.h"
#include "service/command_server.h"
#include "service/curve_keys.h"
#include "service/data_dir.h"
#include "service/endpoint.h"
#include "service/protocol.h"
#include "service/publisher.h"
#include "service/recorder.h"
#include "service/server_outputs.h"
#include "service/simulation_thread.h"
#include "service/zap_handler.h"
#include "core/preparation/packing.h"
#include "preparation_desk.h"
#include "preparation_guard.h"
#include "threads_option.h"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }
// A Shutdown or Stop on the command socket while the layer is prepared.
std::atomic<bool> g_stop_command{false};

const char* kUsage =
    "usage: gouge-server (--scene NAME|FILE | --restore CHECKPOINT) [options]\n"
    "       gouge-server --keygen NAME --keys DIR   write DIR/NAME.key and DIR/NAME.key_secret\n"
    "  --bind ENDPOINT      command socket (default tcp://127.0.0.1:5555; port 0 picks one)\n"
    "  --pub-bind ENDPOINT  diagnostics socket (default: same host, a free port)\n"
    "  --port-file PATH     write the bound endpoints there (JSON) once ready\n"
    "  --run-file PATH.h5   record the run (HDF5; docs/run-file.md); a file already there\n"
    "                       is kept, renamed PATH.N.h5 (the first free N), never replaced\n"
    "  --overwrite-run-file replace an existing run file instead of keeping it\n"
    "  --cache DIR          prepared packings (default build/cache)\n"
    "  --flush-seconds S    run-file flush period (default 1)\n"
    "  --data-dir DIR       where Checkpoint/Restore names live (default: the run file's folder)\n"
    "  --keys DIR           CURVE: DIR/server.key_secret and client keys in DIR/{observe,steer,admin}/\n"
    "  --allow-remote       allow binding a non-loopback address (needs --keys)\n"
    "  --max-memory SIZE    refuse a layer whose preparation would need more (e.g. 8G; default: the\n"
    "                       machine's MemAvailable)\n"
    "  --max-peers N        command connections at once (default 256); a client past them\n"
    "                       is refused at its handshake (docs/deploy.md, \"Greedy peers\")\n"
    "  --threads N          threads of the step (default: the scene's integration.threads, else\n"
    "                       every CPU the process may use (affinity mask, cgroup quota) from 4000\n"
    "                       grains, 1 below); any N gives the same results\n";

const char* kHowToMakeKeys =
    "make keys with:\n"
    "  python -m gouge keygen server --out KEYS\n"
    "  python -m gouge keygen alice --out alice-keys --server-keys KEYS --role steer\n"
    "then start with --keys KEYS (docs/deploy.md)\n";

struct Options {
    std::string scene, restore, bind = "tcp://127.0.0.1:5555", pub_bind, port_file, run_file;
    std::string cache = "build/cache";
    std::string data_dir, keys, keygen;
    double flush_seconds = 1.0;
    double max_memory = 0;  // bytes; 0: MemAvailable
    bool allow_remote = false;
    bool overwrite_run_file = false;
    int threads = 0;  // 0: not given
    int max_peers = 256;
};

Options parse(int argc, char** argv) {
    Options o;
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        auto value = [&]() -> std::string {
            if (k + 1 >= argc) {
                std::cerr << "gouge-server: " << a << " needs a value\n" << kUsage;
                std::exit(2);
            }
            return argv[++k];
        };
        if (a == "--scene")
            o.scene = value();
        else if (a == "--restore")
            o.restore = value();
        else if (a == "--bind")
            o.bind = value();
        else if (a == "--pub-bind")
            o.pub_bind = value();
        else if (a == "--port-file")
            o.port_file = value();
        else if (a == "--run-file")
            o.run_file = value();
        else if (a == "--cache")
            o.cache = value();
        else if (a == "--flush-seconds")
            o.flush_seconds = std::atof(value().c_str());
        else if (a == "--data-dir")
            o.data_dir = value();
        else if (a == "--keys")
            o.keys = value();
        else if (a == "--keygen")
            o.keygen = value();
        else if (a == "--allow-remote")
            o.allow_remote = true;
        else if (a == "--overwrite-run-file")
            o.overwrite_run_file = true;
        else if (a == "--threads")
            o.threads = gouge::parse_threads_option(value(), "gouge-server");
        else if (a == "--max-peers") {
            const std::string text = value();
            char* end = nullptr;
            const long n = std::strtol(text.c_str(), &end, 10);
            if (text.empty() || *end != '\0' || n < 1 || n > 100000) {
                std::cerr << "gouge-server: --max-peers " << text
                          << ": expected an integer from 1 to 100000\n";
                std::exit(2);
            }
            o.max_peers = static_cast<int>(n);
        }
        else if (a == "--max-memory") {
            const std::string text = value();
            o.max_memory = gouge::parse_bytes(text);
            if (!(o.max_memory > 0)) {
                std::cerr << "gouge-server: --max-memory " << text
                          << ": expected a size in bytes, or with k, M or G (e.g. 8G)\n";
                std::exit(2);
            }
        }
        else if (a == "-h" || a == "--help") {
            std::cout << kUsage;
            std::exit(0);
        } else {
            std::cerr << "gouge-server: unknown argument '" << a << "'\n" << kUsage;
            std::exit(2);
        }
    }
    if (!o.keygen.empty()) {
        if (o.keys.empty()) {
            std::cerr << "gouge-server: --keygen NAME needs --keys DIR (where to write)\n";
            std::exit(2);
        }
        return o;
    }
    if (o.scene.empty() == o.restore.empty()) {
        std::cerr << "gouge-server: give exactly one of --scene and --restore\n" << kUsage;
        std::exit(2);
    }
    if (!(o.flush_seconds > 0 && o.flush_seconds < 3600)) {
        std::cerr << "gouge-server: --flush-seconds must be in (0, 3600)\n";
        std::exit(2);
    }
    if (o.pub_bind.empty()) o.pub_bind = gouge::service::same_host_any_port(o.bind);
    return o;
}

// `threads_source`: why the step has the thread count it was given (Info).
// `desk` is told how the preparation goes, for the clients that ask.
gouge::World initial_world(const Options& o, std::string& threads_source, gouge::PreparationDesk& desk) {
    auto log = [](const std::string& line) { std::cerr << "gouge-server: " << line << "\n"; };
    if (!o.restore.empty()) {
        gouge::LoadedState loaded = gouge::load_state(o.restore);
        gouge::World world(loaded.scene, std::move(loaded.state));
        const gouge::ThreadChoice choice = gouge::choose_threads(o.threads, world.scene(), gouge::cpu_budget());
        world.set_threads(choice.threads);
        threads_source = choice.source;
        return world;
    }
    gouge::Scene scene = gouge::scene_from_argument(o.scene);
    const gouge::ThreadChoice choice = gouge::choose_threads(o.threads, scene, gouge::cpu_budget());
    scene.integration.threads = choice.threads;  // preparation too
    threads_source = choice.source;
    gouge::PreparationHooks hooks = gouge::preparation_hooks(log, scene.integration.threads, o.max_memory, &g_stop);
    hooks.before_preparing = [check = hooks.before_preparing, &desk, threads = scene.integration.threads](
                                 const gouge::Scene& s) {
        check(s);
        desk.preparing(gouge::estimate_preparation(s).seconds(threads));
    };
    hooks.stop_requested = [] { return g_stop.load() || g_stop_command.load(); };
    hooks.progress = [&desk](const gouge::PreparationProgress& p) { desk.progress(p); };
    return gouge::load_or_prepare(scene, o.cache, hooks);
}

int keygen(const Options& o) {
    try {
        const std::string key = gouge::service::write_key_pair(o.keys, o.keygen);
        std::cout << "wrote " << o.keys << "/" << o.keygen << ".key (public " << key << ") and "
                  << o.keygen << ".key_secret (mode 0600)\n";
        return 0;
    } catch (const std::exception& e) {
        std::cerr << "gouge-server: " << e.what() << "\n";
        return 1;
    }
}

// --data-dir, else the run file's folder, else none. The key directory may
// not be inside it (an admin client could otherwise overwrite keys).
gouge::service::DataDir data_directory(const Options& o) {
    namespace fs = std::filesystem;
    std::string root = o.data_dir;
    if (root.empty() && !o.run_file.empty())
        root = fs::absolute(o.run_file).parent_path().string();
    if (root.empty()) return {};
    gouge::service::DataDir dir(root, o.run_file);
    if (!o.keys.empty()) {
        const std::string keys = fs::weakly_canonical(o.keys).string();
        auto within = [](const std::string& a, const std::string& b) {
            return a == b || (a.size() > b.size() && a.compare(0, b.size(), b) == 0 &&
                              a[b.size()] == '/');
        };
        if (within(keys, dir.root()) || within(dir.root(), keys))
            throw std::runtime_error("the key directory " + keys + " and the data directory " +
                                     dir.root() + " must not contain one another");
    }
    return dir;
}

// A run file already at --run-file is an earlier run's record (with
// Restart=on-failure, the crashed run's): kept under a new name unless the
// operator asked to overwrite it. Either way the log and Info say so.
struct RunFileStart {
    gouge::KeptRunFile kept;
    gouge::RunFile::Existing existing = gouge::RunFile::Existing::refuse;
    std::string previous;  // for Info
};

RunFileStart start_run_file(const Options& o) {
    RunFileStart start;
    struct stat st {};
    const bool exists = ::lstat(o.run_file.c_str(), &st) == 0;
    if (o.overwrite_run_file) {
        start.existing = gouge::RunFile::Existing::overwrite;
        if (exists) {
            start.previous = "overwritten";
            std::cerr << "gouge-server: run file " << o.run_file
                      << " existed: overwritten (--overwrite-run-file)\n";
        }
        return start;
    }
    if (!exists) return start;
    start.kept = gouge::keep_existing_run_file(o.run_file);
    start.previous = "kept as " + start.kept.run_file;
    std::cerr << "gouge-server: run file " << o.run_file << " existed: kept as "
              << start.kept.run_file
              << (start.kept.xdmf.empty() ? "" : " (and its XDMF as " + start.kept.xdmf + ")")
              << "; this run records to " << o.run_file
              << " (--overwrite-run-file replaces instead)\n";
    return start;
}

gouge::service::KeyPair server_key_pair(const std::string& keys_dir) {
    const std::string path = keys_dir + "/server.key_secret";
    gouge::service::KeyPair keys = gouge::service::read_secret_key(path);
    const auto allowed = gouge::service::read_allowed_keys(keys_dir);
    std::cerr << "gouge-server: " << allowed.size() << " client key(s) in " << keys_dir << "\n";
    return keys;
}
}  // namespace

int main(int argc, char** argv) {
    using namespace gouge::service;
    const Options options = parse(argc, argv);
    if (!options.keygen.empty()) return keygen(options);
    if (!options.keys.empty() && !curve_available()) {
        std::cerr << "gouge-server: --keys needs CURVE, and this libzmq was built without it "
                     "(zmq_has(\"curve\") is false; Debian's libzmq5 has it)\n";
        return 2;
    }
    if (options.allow_remote && options.keys.empty()) {
        std::cerr << "gouge-server: refusing --allow-remote without --keys: anyone who can "
                     "reach the port could drive the server\n"
                  << kHowToMakeKeys;
        return 2;
    }
    for (const std::string& e : {options.bind, options.pub_bind})
        if (!options.allow_remote && !is_loopback(e)) {
            std::cerr << "gouge-server: refusing to bind " << e
                      << ": not a loopback address; pass --allow-remote together with --keys\n"
                      << kHowToMakeKeys;
            return 2;
        }
    // Malformed input is answered with an error reply; protobuf's own log
    // lines about it would only be noise.
    google::protobuf::SetLogHandler(nullptr);

    struct sigaction action {};
    action.sa_handler = on_signal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    std::signal(SIGPIPE, SIG_IGN);

    try {
        const DataDir data_dir = data_directory(options);
        std::optional<KeyPair> server_keys;
        if (!options.keys.empty()) server_keys = server_key_pair(options.keys);
        zmq::context_t context(1);
        // The ZAP handler binds first, so that no handshake goes unchecked.
        // Without keys it is there to hold the number of peers.
        auto zap = std::make_unique<ZapHandler>(context, options.keys);
        const KeyPair* curve = server_keys ? &*server_keys : nullptr;
        CommandServer commands(context, options.bind, curve, zap.get(), options.max_peers);
        std::string threads_source;
        gouge::World world = [&] {
            gouge::PreparationDesk desk(commands, g_stop_command);
            std::cerr << "gouge-server: command endpoint " << commands.endpoint()
                      << " answers while the layer is made ready (\"preparing\"); Shutdown or "
                         "Stop there ends its preparation"
                      << std::endl;
            return initial_world(options, threads_source, desk);
        }();
        Publisher publisher(context, options.pub_bind, curve);

        std::unique_ptr<Recorder> recorder;
        std::string run_file_previous;
        if (!options.run_file.empty()) {
            const RunFileStart start = start_run_file(options);
            run_file_previous = start.previous;
            gouge::RunFileHeader header{world.scene().name,
                                        gouge::scene_to_json(world.scene()),
                                        world.scene().units,
                                        world.dt(),
                                        server_version(),
                                        gouge::v1::PROTOCOL_VERSION,
                                        world.scene().fluid.has_value(),
                                        start.kept.run_file};
            // A full disk stops the recording, not the server: clients hear of it
            // as an error event (the run file cannot hold this one).
            auto tell_clients = [&publisher](long step, double time, const std::string& why) {
                gouge::v1::Event e;
                e.set_step(step);
                e.set_time(time);
                e.set_kind("error");
                e.set_detail(why);
                publisher.publish(std::move(e));
            };
            recorder = std::make_unique<Recorder>(
                std::make_unique<gouge::RunFile>(options.run_file, header, start.existing),
                std::chrono::milliseconds(static_cast<long>(options.flush_seconds * 1000)),
                tell_clients);
        }
        ServerOutputs outputs(&publisher, recorder.get());
        Processor processor(std::move(world), outputs,
                            {publisher.endpoint(), options.run_file, data_dir, run_file_previous, threads_source});
        if (!options.restore.empty()) processor.restore_checkpoint(options.restore);
        SimulationThread simulation(processor, context, commands.reply_endpoint());

        std::cout << "gouge-server " << server_version() << ": scene "
                  << processor.world().scene().name << "\n"
                  << "command endpoint " << commands.endpoint() << "\n"
                  << "pub endpoint " << publisher.endpoint() << "\n"
                  << "data directory "
                  << (data_dir.configured() ? data_dir.root() : "(none: no checkpoints)") << "\n"
                  << "threads " << processor.world().threads() << " (" << threads_source << ")\n"
                  << "time step " << gouge::match_accuracy_preset(processor.world().scene()).summary << "\n"
                  << "authentication "
                  << (curve ? "CURVE, keys in " + options.keys : std::string("none (loopback)"))
                  << std::endl;
        if (processor.world().scene().fluid) {
            const gouge::FluidModelChoice choice = gouge::assess_fluid_model(processor.world());
            (choice.poor ? std::cerr : std::cout) << (choice.poor ? "gouge-server: warning: " : "")
                                                  << choice.note << std::endl;
        }
        if (!options.port_file.empty()) {
            const std::string temporary = options.port_file + ".tmp";
            {
                std::ofstream out(temporary);
                out << "{\"command\": \"" << commands.endpoint() << "\", \"pub\": \""
                    << publisher.endpoint() << "\", \"pid\": " << getpid() << "}\n";
            }
            std::rename(temporary.c_str(), options.port_file.c_str());
        }

        commands.serve(simulation, g_stop);
        simulation.stop();
        publisher.stop();
        if (recorder) recorder->stop();
        zap->stop();
        std::cout << "gouge-server: stopped at step " << processor.world().step_count()
                  << std::endl;
    } catch (const gouge::PreparationCancelled& e) {
        // Stopped as asked, before serving: a clean exit, as after serving.
        std::cerr << "gouge-server: stopped by "
                  << (g_stop_command.load() ? "a Shutdown or Stop command" : "a signal")
                  << " while preparing the layer: " << e.what() << "\n";
        return 0;
    } catch (const std::exception& e) {
        std::cerr << "gouge-server: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
