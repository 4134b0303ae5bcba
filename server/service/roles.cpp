#include "service/roles.h"

#include "service/protocol.h"

namespace gouge::service {

std::string role_name(Role role) {
    switch (role) {
        case Role::observe:
            return "observe";
        case Role::steer:
            return "steer";
        case Role::admin:
            return "admin";
    }
    return "admin";
}

std::optional<Role> parse_role(const std::string& name) {
    for (Role r : {Role::observe, Role::steer, Role::admin})
        if (role_name(r) == name) return r;
    return std::nullopt;
}

namespace {
// The run file is the experiment's record: what changes what it holds is
// steering, whoever only watches may not. Frames (every, fields) are not
// recorded.
bool changes_recording(const v1::StreamRequest& s) {
    return s.record_every() != 0 || s.profile_every() != 0 || s.profile_bins() != 0 ||
           s.slip_velocity() != 0 ||  // slip events are recorded
           s.has_snapshot_every();    // even 0: it stops what the record holds
}

std::string why_needed(const v1::Request& request) {
    if (request.has_stream() && changes_recording(request.stream()))
        return " (record_every, profile_every, profile_bins, slip_velocity and snapshot_every "
               "change the run "
               "file's record; every and fields are an observer's)";
    if (request.has_snapshot() && request.snapshot().record())
        return " (record: true adds to the run file; without it a snapshot is an observer's)";
    return "";
}
}  // namespace

Role role_needed(const v1::Request& request) {
    switch (request.command_case()) {
        case v1::Request::kSnapshot:
            return request.snapshot().record() ? Role::steer : Role::observe;
        case v1::Request::kStream:
            return changes_recording(request.stream()) ? Role::steer : Role::observe;
        case v1::Request::kInfo:
        case v1::Request::kQuery:
            return Role::observe;
        case v1::Request::kSetLoad:
        case v1::Request::kRun:
        case v1::Request::kPause:
        case v1::Request::kResume:
        case v1::Request::kStop:
            return Role::steer;
        case v1::Request::kCheckpoint:
        case v1::Request::kRestore:
        case v1::Request::kShutdown:
        case v1::Request::COMMAND_NOT_SET:
            break;
    }
    // Anything new or unknown needs the most trust until someone decides.
    return Role::admin;
}

std::optional<v1::Error> check_role(const v1::Request& request, Role caller,
                                    const std::string& who) {
    const Role needed = role_needed(request);
    if (static_cast<int>(caller) >= static_cast<int>(needed)) return std::nullopt;
    const std::string command = command_name(request);
    return make_error("forbidden", command, "key " + who + " has role " + role_name(caller),
                      "a key with role " + role_name(needed) +
                          (needed == Role::admin ? "" : " or above") + " for " + command +
                          why_needed(request));
}

std::string user_id(Role role, const std::string& key_name) {
    return role_name(role) + "/" + key_name;
}

std::optional<Caller> parse_user_id(const std::string& id) {
    const auto slash = id.find('/');
    if (slash == std::string::npos) return std::nullopt;
    const auto role = parse_role(id.substr(0, slash));
    if (!role) return std::nullopt;
    return Caller{*role, id.substr(slash + 1)};
}

}  // namespace gouge::service
