#pragma once
// Writing a file so that its name only ever shows a complete file: the bytes
// go to a temporary beside it, which is then renamed over the name. The
// temporary's name is random and it is created with O_CREAT | O_EXCL |
// O_NOFOLLOW, so nothing planted under a predictable name (a symlink out of
// the folder) is ever followed or overwritten; everything is relative to a
// folder descriptor, so a folder swapped for a symlink mid-way cannot
// redirect it. A failed write removes its temporary.
#include <string>

namespace gouge {

// Owns a file descriptor (-1: none).
class UniqueFd {
  public:
    UniqueFd() = default;
    explicit UniqueFd(int fd) : fd_(fd) {}
    ~UniqueFd();
    UniqueFd(UniqueFd&& o) noexcept : fd_(o.release()) {}
    UniqueFd& operator=(UniqueFd&& o) noexcept;
    UniqueFd(const UniqueFd&) = delete;
    UniqueFd& operator=(const UniqueFd&) = delete;
    int get() const { return fd_; }
    int release() {
        const int fd = fd_;
        fd_ = -1;
        return fd;
    }
    explicit operator bool() const { return fd_ >= 0; }

  private:
    int fd_ = -1;
};

// Writes `bytes` to `name` in the folder `folder_fd` (fsync'ed before the
// rename, so a crash leaves the old file or the whole new one). Throws
// std::runtime_error naming `shown`.
void write_file_atomically(int folder_fd, const std::string& name, const std::string& bytes,
                           const std::string& shown);

// The same for a path: its folder is opened once, then as above.
void write_file_atomically(const std::string& path, const std::string& bytes);

}  // namespace gouge
