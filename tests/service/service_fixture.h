#pragma once
// A small prepared layer shared by the service tests (prepared once per
// process: ~0.1 s for 200 grains).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/preparation/packing.h"
#include "core/scene/scene.h"
#include "gouge.pb.h"
#include "service/processor.h"

namespace gouge::service::testing {

inline const Scene& small_scene() {
    static const Scene scene = parse_scene(
        R"({"name": "service-test", "grains": {"interior": 200, "aspect": 2.0, "seed": 5},
            "integration": {"c_dt": 0.2}})");
    return scene;
}

inline World small_world() {
    static const WorldState prepared = prepare_layer(small_scene()).export_state();
    return World(small_scene(), prepared);
}

inline v1::Request request(std::uint64_t id = 1) {
    v1::Request r;
    r.set_protocol(v1::PROTOCOL_VERSION);
    r.set_request_id(id);
    return r;
}

inline v1::Reply run_steps(Processor& p, long steps) {
    v1::Request r = request();
    r.mutable_run()->set_steps(steps);
    v1::Reply reply = p.handle(r);
    while (p.wants_to_step()) p.step();
    return reply;
}

inline std::string temp_dir() {
    const auto dir = std::filesystem::temp_directory_path() / "gouge-service-tests";
    std::filesystem::create_directories(dir);
    return dir.string();
}

// A per-process name inside temp_dir(), and its full path.
inline std::string temp_name(const std::string& name) {
    return std::to_string(::getpid()) + "-" + name;
}
inline std::string temp_path(const std::string& name) { return temp_dir() + "/" + temp_name(name); }

// A processor's service info whose data directory is temp_dir().
inline ServiceInfo with_data_dir() {
    ServiceInfo info;
    info.data_dir = DataDir(temp_dir());
    return info;
}

}  // namespace gouge::service::testing
