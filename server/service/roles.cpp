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

Role role_needed(const v1::Request& request) {
    switch (request.command_case()) {
        case v1::Request::kInfo:
        case v1::Request::kQuery:
        case v1::Request::kSnapshot:
        case v1::Request::kStream:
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
                          (needed == Role::admin ? "" : " or above") + " for " + command);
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
