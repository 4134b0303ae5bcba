// gouge-server: one simulated layer, driven over ZeroMQ (proto/gouge.proto).
//   gouge-server --scene NAME|FILE | --restore CHECKPOINT  [options]
// Prints the bound endpoints when ready; stops cleanly on SIGINT, SIGTERM or
// a Shutdown command (the run file is flushed and closed).
#include <google/protobuf/stubs/logging.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include "io/packing_cache.h"
#include "io/state_file.h"
#include "service/command_server.h"
#include "service/endpoint.h"
#include "service/protocol.h"
#include "service/publisher.h"
#include "service/recorder.h"
#include "service/server_outputs.h"
#include "service/simulation_thread.h"
#include "threads_option.h"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

const char* kUsage =
    "usage: gouge-server (--scene NAME|FILE | --restore CHECKPOINT) [options]\n"
    "  --bind ENDPOINT      command socket (default tcp://127.0.0.1:5555; port 0 picks one)\n"
    "  --pub-bind ENDPOINT  diagnostics socket (default: same host, a free port)\n"
    "  --port-file PATH     write the bound endpoints there (JSON) once ready\n"
    "  --run-file PATH.h5   record the run (HDF5; docs/run-file.md)\n"
    "  --cache DIR          prepared packings (default build/cache)\n"
    "  --flush-seconds S    run-file flush period (default 1)\n"
    "  --allow-remote       allow binding a non-loopback address (no authentication!)\n"
    "  --threads N          threads of the step (default: the scene's integration.threads,\n"
    "                       else the machine's cores); any N gives the same results\n";

struct Options {
    std::string scene, restore, bind = "tcp://127.0.0.1:5555", pub_bind, port_file, run_file;
    std::string cache = "build/cache";
    double flush_seconds = 1.0;
    bool allow_remote = false;
    int threads = 0;  // 0: not given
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
        else if (a == "--allow-remote")
            o.allow_remote = true;
        else if (a == "--threads")
            o.threads = gouge::parse_threads_option(value(), "gouge-server");
        else if (a == "-h" || a == "--help") {
            std::cout << kUsage;
            std::exit(0);
        } else {
            std::cerr << "gouge-server: unknown argument '" << a << "'\n" << kUsage;
            std::exit(2);
        }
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

gouge::World initial_world(const Options& o) {
    auto log = [](const std::string& line) { std::cerr << "gouge-server: " << line << "\n"; };
    if (!o.restore.empty()) {
        gouge::LoadedState loaded = gouge::load_state(o.restore);
        gouge::World world(loaded.scene, std::move(loaded.state));
        world.set_threads(gouge::chosen_threads(o.threads, world.scene()));
        return world;
    }
    gouge::Scene scene = gouge::scene_from_argument(o.scene);
    scene.integration.threads = gouge::chosen_threads(o.threads, scene);  // preparation too
    return gouge::load_or_prepare(scene, o.cache, log);
}
}  // namespace

int main(int argc, char** argv) {
    using namespace gouge::service;
    const Options options = parse(argc, argv);
    for (const std::string& e : {options.bind, options.pub_bind})
        if (!options.allow_remote && !is_loopback(e)) {
            std::cerr << "gouge-server: refusing to bind " << e
                      << ": not a loopback address (the protocol has no authentication); "
                         "pass --allow-remote to do it anyway\n";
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
        gouge::World world = initial_world(options);
        zmq::context_t context(1);
        CommandServer commands(context, options.bind);
        Publisher publisher(context, options.pub_bind);

        std::unique_ptr<Recorder> recorder;
        if (!options.run_file.empty()) {
            gouge::RunFileHeader header{world.scene().name,
                                        gouge::scene_to_json(world.scene()),
                                        world.scene().units,
                                        world.dt(),
                                        server_version(),
                                        gouge::v1::PROTOCOL_VERSION,
                                        world.scene().fluid.has_value()};
            recorder = std::make_unique<Recorder>(
                std::make_unique<gouge::RunFile>(options.run_file, header),
                std::chrono::milliseconds(static_cast<long>(options.flush_seconds * 1000)));
        }
        ServerOutputs outputs(&publisher, recorder.get());
        Processor processor(std::move(world), outputs, {publisher.endpoint(), options.run_file});
        if (!options.restore.empty()) processor.restore_checkpoint(options.restore);
        SimulationThread simulation(processor, context, commands.reply_endpoint());

        std::cout << "gouge-server " << server_version() << ": scene "
                  << processor.world().scene().name << "\n"
                  << "command endpoint " << commands.endpoint() << "\n"
                  << "pub endpoint " << publisher.endpoint() << std::endl;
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
        std::cout << "gouge-server: stopped at step " << processor.world().step_count()
                  << std::endl;
    } catch (const std::exception& e) {
        std::cerr << "gouge-server: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
