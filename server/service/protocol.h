#pragma once
// The envelope of the command socket: size limit, parsing, protocol version
// and error replies. Nothing here touches the World, so the I/O thread can
// refuse a malformed request without disturbing the simulation.
#include <cstddef>
#include <optional>
#include <string>

#include "gouge.pb.h"

namespace gouge::service {

// A request larger than this is refused unparsed. Requests are small (the
// largest is a path); replies may be large (snapshots).
constexpr std::size_t kMaxRequestBytes = 1 << 20;

std::string server_version();  // e.g. "0.1.0"

// An error as carried in a reply: code, offending field, its value, what is allowed.
v1::Error make_error(const std::string& code, const std::string& field, const std::string& value,
                     const std::string& allowed);

v1::Reply error_reply(std::uint64_t request_id, const v1::Error& error);
// A reply that succeeded, with nothing in it yet.
v1::Reply ok_reply(std::uint64_t request_id);

// Parses and checks a request envelope (size, protobuf, protocol version, a
// command present). On failure `error` is set and the result is empty.
std::optional<v1::Request> parse_request(const void* data, std::size_t size, v1::Reply& error);

// Name of the request's command as in the proto ("set_load"), "" if none.
std::string command_name(const v1::Request& request);

// A double as text for error messages (keeps nan/inf readable).
std::string number_text(double v);

}  // namespace gouge::service
