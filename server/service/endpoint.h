#pragma once
// Endpoint handling shared by the command and diagnostics sockets.
#include <string>
#include <zmq.hpp>

namespace gouge::service {

// True for endpoints reachable only from this machine (127.x, localhost,
// ::1, ipc://, inproc://).
bool is_loopback(const std::string& endpoint);

// Binds `socket`; a tcp port 0 (or *) picks a free port. Returns the endpoint
// actually bound. Throws std::runtime_error naming the endpoint.
std::string bind_socket(zmq::socket_t& socket, const std::string& endpoint);

// The same host with port 0, for the diagnostics socket by default.
std::string same_host_any_port(const std::string& endpoint);

}  // namespace gouge::service
