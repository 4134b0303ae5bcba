#pragma once
// Where a client may name files: Checkpoint and Restore take a name inside
// the server's data directory (--data-dir, default the run file's folder).
// The operator's own paths (--restore, --run-file) are not confined; only
// names that arrive over the wire are. Pure file-system checks, no sockets.
#include <optional>
#include <string>
#include <variant>

#include "gouge.pb.h"

namespace gouge::service {

class DataDir {
  public:
    DataDir() = default;  // none: client-named files are refused
    // `root` must be an existing directory; it is resolved (symlinks, "..")
    // once, here. `protected_file`: a file clients may not overwrite (the
    // run file). Throws std::runtime_error naming the directory.
    explicit DataDir(const std::string& root, const std::string& protected_file = "");

    bool configured() const { return !root_.empty(); }
    const std::string& root() const { return root_; }

    enum class Use { write, read };
    // The real path for client-given `name`, or the error naming `field`,
    // the value and the rule it broke. Symlinks are followed and must stay
    // inside; for writing, the folder must exist and the target must not be
    // the protected file or a directory; for reading, a regular file.
    std::variant<std::string, v1::Error> resolve(const std::string& field, const std::string& name,
                                                 Use use) const;

  private:
    std::string root_;            // canonical, no trailing '/'
    std::string protected_file_;  // canonical, or ""
};

}  // namespace gouge::service
