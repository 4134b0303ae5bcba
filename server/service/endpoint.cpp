#include "service/endpoint.h"

#include <stdexcept>

namespace gouge::service {

namespace {
// Splits "tcp://host:port" into host and port ("" when not tcp).
bool split_tcp(const std::string& endpoint, std::string& host, std::string& port) {
    const std::string prefix = "tcp://";
    if (endpoint.rfind(prefix, 0) != 0) return false;
    const std::string rest = endpoint.substr(prefix.size());
    const auto colon = rest.rfind(':');
    if (colon == std::string::npos) return false;
    host = rest.substr(0, colon);
    port = rest.substr(colon + 1);
    return true;
}
}  // namespace

bool is_loopback(const std::string& endpoint) {
    if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return true;
    std::string host, port;
    if (!split_tcp(endpoint, host, port)) return false;
    return host == "localhost" || host == "[::1]" || host == "::1" || host.rfind("127.", 0) == 0;
}

std::string bind_socket(zmq::socket_t& socket, const std::string& endpoint) {
    std::string host, port, target = endpoint;
    if (split_tcp(endpoint, host, port) && port == "0") target = "tcp://" + host + ":*";
    try {
        socket.bind(target);
    } catch (const zmq::error_t& e) {
        throw std::runtime_error("cannot bind " + endpoint + ": " + e.what());
    }
    return socket.get(zmq::sockopt::last_endpoint);
}

std::string same_host_any_port(const std::string& endpoint) {
    std::string host, port;
    if (split_tcp(endpoint, host, port)) return "tcp://" + host + ":0";
    if (endpoint.rfind("ipc://", 0) == 0) return endpoint + ".pub";
    return endpoint + "-pub";
}

}  // namespace gouge::service
