#pragma once
// Where a client may name files: Checkpoint and Restore take a name inside
// the server's data directory (--data-dir, default the run file's folder).
// The operator's own paths (--restore, --run-file) are not confined; only
// names that arrive over the wire are. Pure file-system checks, no sockets.
//
// Names are resolved beneath a descriptor of the directory, opened once,
// without following any symlink (openat2 RESOLVE_BENEATH | RESOLVE_NO_SYMLINKS,
// or an O_NOFOLLOW walk where the kernel lacks openat2): a directory swapped
// for a symlink while a checkpoint or restore is under way cannot lead the
// file outside, and a restored file is opened once, by descriptor.
#include <memory>
#include <set>
#include <string>
#include <variant>

#include "gouge.pb.h"
#include "io/atomic_file.h"

namespace gouge::service {

class DataDir {
  public:
    DataDir() = default;  // none: client-named files are refused
    // `root` must be an existing directory; it is resolved (symlinks, "..")
    // and opened once, here. `run_file`: a file clients may not overwrite,
    // nor its companions (its XDMF, earlier runs kept beside it as
    // STEM.N.EXT and STEM.N.xdmf). Throws std::runtime_error naming the
    // directory.
    explicit DataDir(const std::string& root, const std::string& run_file = "");

    bool configured() const { return !root_.empty(); }
    const std::string& root() const { return root_; }

    // Where a checkpoint goes: its folder, open, and its name in it.
    struct WriteTarget {
        UniqueFd folder;
        std::string name;
    };
    // For writing: the folder must exist, the name must not be a directory,
    // a symlink, the run file or one of its companions. The error names
    // `field`, the value and the rule it broke.
    std::variant<WriteTarget, v1::Error> open_for_write(const std::string& field,
                                                        const std::string& name) const;
    // For reading: an existing regular file, opened read-only.
    std::variant<UniqueFd, v1::Error> open_for_read(const std::string& field,
                                                    const std::string& name) const;

  private:
    std::string root_;                  // canonical, no trailing '/'
    std::shared_ptr<UniqueFd> root_fd_;  // O_PATH; shared by copies
    std::string run_file_;              // canonical, or ""
};

}  // namespace gouge::service
