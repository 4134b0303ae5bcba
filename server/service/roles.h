#pragma once
// What each client key may do. Roles nest: observe < steer < admin. They are
// checked where commands are dispatched (CommandServer), before a command
// reaches the simulation thread, so the Processor never sees who is asking.
#include <optional>
#include <string>

#include "gouge.pb.h"

namespace gouge::service {

enum class Role { observe = 0, steer = 1, admin = 2 };

std::string role_name(Role role);                        // "observe", ...
std::optional<Role> parse_role(const std::string& name);  // nullopt if unknown

// observe: info, query, snapshot, stream; steer: also set_load, run, pause,
// resume, stop; admin: also checkpoint, restore, shutdown.
Role role_needed(const v1::Request& request);

// The `forbidden` error when `caller` (known as `who`) may not send
// `request`, naming the role it needs; nullopt when allowed.
std::optional<v1::Error> check_role(const v1::Request& request, Role caller,
                                    const std::string& who);

// A ZAP user id carries both: "steer/alice". parse_user_id splits it; an
// unparsable id gets nullopt (and the caller refuses the command).
std::string user_id(Role role, const std::string& key_name);
struct Caller {
    Role role;
    std::string key_name;
};
std::optional<Caller> parse_user_id(const std::string& id);

}  // namespace gouge::service
