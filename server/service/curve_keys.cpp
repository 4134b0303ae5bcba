#include "service/curve_keys.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace gouge::service {

namespace fs = std::filesystem;

namespace {
constexpr std::size_t kZ85KeyLength = 40;

// The value of "field = value" in a key file, "" if absent.
std::string field_of(const std::string& path, const std::string& field) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("key file " + path + ": cannot be read");
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        const auto eq = line.find('=');
        if (eq == std::string::npos) continue;
        auto trim = [](std::string s) {
            const auto a = s.find_first_not_of(" \t\r");
            const auto b = s.find_last_not_of(" \t\r");
            return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
        };
        if (trim(line.substr(0, eq)) == field) return trim(line.substr(eq + 1));
    }
    return "";
}

std::string binary_key(const std::string& z85, const std::string& path) {
    std::string out(32, '\0');
    if (z85.size() != kZ85KeyLength ||
        !zmq_z85_decode(reinterpret_cast<std::uint8_t*>(out.data()), z85.c_str()))
        throw std::runtime_error("key file " + path + ": not a 40-character Z85 CURVE key");
    return out;
}

void write_file(const std::string& path, const std::string& text, mode_t mode) {
    // O_EXCL: never replace (or follow a symlink to) an existing file.
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW, mode);
    if (fd < 0)
        throw std::runtime_error("cannot create " + path + ": " + std::strerror(errno) +
                                 (errno == EEXIST ? " (remove the old key first)" : ""));
    const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
    ::fchmod(fd, mode);  // whatever the umask says
    ::close(fd);
    if (!ok) throw std::runtime_error("cannot write " + path);
}
}  // namespace

bool curve_available() { return zmq_has("curve") == 1; }

KeyPair read_secret_key(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0)
        throw std::runtime_error("secret key " + path + ": " + std::strerror(errno));
    if (st.st_mode & 077)
        throw std::runtime_error("secret key " + path +
                                 " can be read by group or others; chmod 600 it");
    KeyPair k{field_of(path, "public-key"), field_of(path, "secret-key")};
    binary_key(k.public_z85, path);
    binary_key(k.secret_z85, path);
    return k;
}

std::string read_public_key(const std::string& path) {
    const std::string z85 = field_of(path, "public-key");
    binary_key(z85, path);
    return z85;
}

std::map<std::string, AllowedKey> read_allowed_keys(const std::string& keys_dir, bool skip_bad) {
    std::map<std::string, AllowedKey> out;
    for (Role role : {Role::observe, Role::steer, Role::admin}) {
        const fs::path folder = fs::path(keys_dir) / role_name(role);
        std::error_code ec;
        if (!fs::is_directory(folder, ec)) continue;
        for (const fs::directory_entry& entry : fs::directory_iterator(folder, ec)) {
            if (entry.path().extension() != ".key" || !entry.is_regular_file(ec)) continue;
            try {
                const std::string path = entry.path().string();
                const std::string key = binary_key(read_public_key(path), path);
                AllowedKey& slot = out[key];
                if (slot.name.empty() || static_cast<int>(role) > static_cast<int>(slot.role))
                    slot = {entry.path().stem().string(), role};
            } catch (const std::exception&) {
                if (!skip_bad) throw;
            }
        }
    }
    return out;
}

std::string write_key_pair(const std::string& dir, const std::string& name) {
    if (name.empty() || name.find('/') != std::string::npos || name[0] == '.')
        throw std::runtime_error("key name '" + name + "': a plain file name is needed");
    char public_key[41], secret_key[41];
    if (zmq_curve_keypair(public_key, secret_key) != 0)
        throw std::runtime_error(std::string("cannot make a CURVE key pair: ") +
                                 zmq_strerror(zmq_errno()));
    fs::create_directories(dir);
    const std::string base = (fs::path(dir) / name).string();
    std::ostringstream secret;
    secret << "# Gouge CURVE key pair \"" << name << "\": keep this file secret (mode 0600)\n"
           << "public-key = " << public_key << "\nsecret-key = " << secret_key << "\n";
    write_file(base + ".key_secret", secret.str(), 0600);
    std::ostringstream pub;
    pub << "# Gouge CURVE public key \"" << name << "\": shareable\n"
        << "public-key = " << public_key << "\n";
    write_file(base + ".key", pub.str(), 0644);
    return public_key;
}

void make_curve_server(zmq::socket_t& socket, const KeyPair& keys) {
    socket.set(zmq::sockopt::curve_server, 1);
    socket.set(zmq::sockopt::curve_secretkey, keys.secret_z85);
    socket.set(zmq::sockopt::zap_domain, "gouge");
}

}  // namespace gouge::service
