#include "service/protocol.h"

#include <cstdio>

#ifndef GOUGE_VERSION
#define GOUGE_VERSION "unknown"
#endif

namespace gouge::service {

std::string server_version() { return GOUGE_VERSION; }

v1::Error make_error(const std::string& code, const std::string& field, const std::string& value,
                     const std::string& allowed) {
    v1::Error e;
    e.set_code(code);
    e.set_field(field);
    e.set_value(value);
    e.set_allowed(allowed);
    std::string message = code;
    if (!field.empty()) message += ": " + field;
    if (!value.empty()) message += " = " + value;
    if (!allowed.empty()) message += "; allowed: " + allowed;
    e.set_message(message);
    return e;
}

v1::Reply error_reply(std::uint64_t request_id, const v1::Error& error) {
    v1::Reply r;
    r.set_protocol(v1::PROTOCOL_VERSION);
    r.set_request_id(request_id);
    r.set_ok(false);
    *r.mutable_error() = error;
    return r;
}

v1::Reply ok_reply(std::uint64_t request_id) {
    v1::Reply r;
    r.set_protocol(v1::PROTOCOL_VERSION);
    r.set_request_id(request_id);
    r.set_ok(true);
    return r;
}

std::optional<v1::Request> parse_request(const void* data, std::size_t size, v1::Reply& error) {
    if (size > kMaxRequestBytes) {
        error =
            error_reply(0, make_error("bad_message", "<message>", std::to_string(size) + " bytes",
                                      "at most " + std::to_string(kMaxRequestBytes) + " bytes"));
        return std::nullopt;
    }
    v1::Request request;
    if (!request.ParseFromArray(data, static_cast<int>(size))) {
        error =
            error_reply(0, make_error("bad_message", "<message>", std::to_string(size) + " bytes",
                                      "a serialized gouge.v1.Request"));
        return std::nullopt;
    }
    if (request.protocol() != v1::PROTOCOL_VERSION) {
        error = error_reply(request.request_id(), make_error("wrong_protocol", "protocol",
                                                             std::to_string(request.protocol()),
                                                             std::to_string(v1::PROTOCOL_VERSION)));
        return std::nullopt;
    }
    if (request.command_case() == v1::Request::COMMAND_NOT_SET) {
        error = error_reply(request.request_id(),
                            make_error("unknown_command", "command", "(none or unknown)",
                                       "one of info, set_load, run, pause, resume, query, "
                                       "snapshot, checkpoint, restore, stream, shutdown, stop"));
        return std::nullopt;
    }
    return request;
}

std::string command_name(const v1::Request& request) {
    const auto* field = v1::Request::descriptor()->FindFieldByNumber(request.command_case());
    return field ? field->name() : "";
}

std::string number_text(double v) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.17g", v);
    return buffer;
}

}  // namespace gouge::service
