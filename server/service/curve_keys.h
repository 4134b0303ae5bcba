#pragma once
// CURVE key files and the server's key directory.
//
//   NAME.key         public key, shareable:  "public-key = <40 Z85 chars>"
//   NAME.key_secret  the pair, mode 0600:    "public-key = ...", "secret-key = ..."
//
// A server's --keys DIR holds server.key_secret (and server.key for clients
// to copy) and one folder per role — observe/, steer/, admin/ — of client
// public keys NAME.key; the file name is the key's name in the journal.
#include <map>
#include <string>
#include <zmq.hpp>

#include "service/roles.h"

namespace gouge::service {

// True when this libzmq was built with CURVE (libsodium).
bool curve_available();

struct KeyPair {
    std::string public_z85, secret_z85;  // 40 characters each
};

// Reads NAME.key_secret; refuses a file that group or others can read.
// Throws std::runtime_error naming the file and what is wrong.
KeyPair read_secret_key(const std::string& path);
// Reads NAME.key (or the public half of a .key_secret); returns Z85.
std::string read_public_key(const std::string& path);

struct AllowedKey {
    std::string name;
    Role role = Role::observe;
};
// Client keys of `keys_dir`, by their 32-byte binary form (as ZAP gives
// them). A key in several role folders gets the highest. Throws on a file
// that is not a key (naming it) unless `skip_bad` is set.
std::map<std::string, AllowedKey> read_allowed_keys(const std::string& keys_dir,
                                                    bool skip_bad = false);

// Writes DIR/NAME.key and DIR/NAME.key_secret (0600), refusing to replace
// existing files. Returns the public key (Z85).
std::string write_key_pair(const std::string& dir, const std::string& name);

// Makes `socket` a CURVE server with `keys` that asks ZAP (domain "gouge").
void make_curve_server(zmq::socket_t& socket, const KeyPair& keys);

}  // namespace gouge::service
