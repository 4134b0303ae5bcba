// gouge-service-bench: what diagnostics cost the simulation thread.
//   gouge-service-bench [--scene NAME|FILE] [--steps N] [--every K] [--repeats R] [--cache DIR]
//                       [--contacts yes|no]
// Runs the same N steps from the same state with PUB frames off and every K
// steps (a real PUB socket; subscribers are irrelevant to this thread by
// design), alternating, and reports medians of the simulation thread's CPU
// time (CLOCK_THREAD_CPUTIME_ID), which other load on the machine barely affects.
// --contacts no: frames without the coordination (StreamRequest.fields), the
// saving of a viewer that does not plot it.
#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <vector>

#include "io/packing_cache.h"
#include "service/processor.h"
#include "service/publisher.h"
#include "service/server_outputs.h"

namespace {
double thread_cpu_seconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
    using namespace gouge::service;
    namespace v1 = gouge::v1;
    std::string scene_arg = "dry-1k", cache = "build/cache";
    long steps = 20000, every = 100;
    int repeats = 5;
    bool contacts = true;
    for (int k = 1; k + 1 < argc; k += 2) {
        const std::string a = argv[k], v = argv[k + 1];
        if (a == "--scene")
            scene_arg = v;
        else if (a == "--steps")
            steps = std::atol(v.c_str());
        else if (a == "--every")
            every = std::atol(v.c_str());
        else if (a == "--repeats")
            repeats = std::atoi(v.c_str());
        else if (a == "--cache")
            cache = v;
        else if (a == "--contacts" && (v == "yes" || v == "no"))
            contacts = v == "yes";
        else {
            std::cerr << "usage: gouge-service-bench [--scene S] [--steps N] [--every K] "
                         "[--repeats R] [--cache DIR] [--contacts yes|no]\n";
            return 2;
        }
    }
    const gouge::Scene scene = gouge::scene_from_argument(scene_arg);
    const gouge::WorldState start = gouge::load_or_prepare(scene, cache).export_state();
    zmq::context_t context(1);
    Publisher publisher(context, "tcp://127.0.0.1:0");
    ServerOutputs outputs(&publisher, nullptr);

    auto measure = [&](long cadence) {
        Processor p(gouge::World(scene, start), outputs);
        v1::Request stream;
        stream.set_protocol(v1::PROTOCOL_VERSION);
        stream.mutable_stream()->set_every(cadence);
        stream.mutable_stream()->set_record_every(1L << 40);
        stream.mutable_stream()->add_fields("observables");
        if (contacts) stream.mutable_stream()->add_fields("contacts");
        p.handle(stream);
        v1::Request run;
        run.set_protocol(v1::PROTOCOL_VERSION);
        run.mutable_run()->set_steps(steps);
        p.handle(run);
        const double t0 = thread_cpu_seconds();
        while (p.wants_to_step()) p.step();
        return thread_cpu_seconds() - t0;
    };
    std::vector<double> off, on;
    measure(1L << 40);  // warm up
    for (int r = 0; r < repeats; ++r) {
        off.push_back(measure(1L << 40));
        on.push_back(measure(every));
    }
    const double m_off = median(off), m_on = median(on);
    const int grains = static_cast<int>(start.grains.x.size());
    std::cout << "scene " << scene.name << ": " << grains << " grains, " << steps
              << " steps, medians of " << repeats << " (simulation-thread CPU time)\n"
              << "  frames off        " << m_off << " s (" << grains * steps / m_off
              << " grain-steps/s)\n"
              << "  frames every " << every << (contacts ? "" : " (no contacts)") << "  " << m_on << " s\n"
              << "  streaming cost    " << 100.0 * (m_on / m_off - 1.0) << " %\n"
              << "  frames dropped    " << publisher.dropped() << "\n";
    return 0;
}
