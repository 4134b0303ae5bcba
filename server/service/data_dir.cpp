#include "service/data_dir.h"

#include <fcntl.h>
#include <linux/openat2.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <system_error>

#include "io/xdmf.h"

#include "service/protocol.h"

namespace gouge::service {

namespace fs = std::filesystem;

namespace {
constexpr std::size_t kMaxNameBytes = 1024;

v1::Error refused(const std::string& field, const std::string& name, const std::string& rule) {
    return make_error("invalid_path", field, name.empty() ? "\"\"" : name, rule);
}

// The lexical rules: a relative name of plain components ("a.state",
// "runs/a.state"). Returns the rule broken, or "".
std::string lexical_rule(const std::string& name) {
    if (name.empty()) return "a file name inside the data directory (got an empty name)";
    if (name.size() > kMaxNameBytes)
        return "a name of at most " + std::to_string(kMaxNameBytes) + " bytes";
    if (name.find('\0') != std::string::npos) return "a name without NUL bytes";
    if (name.front() == '/')
        return "a name relative to the data directory, not an absolute path";
    std::size_t start = 0;
    while (start <= name.size()) {
        const std::size_t end = std::min(name.find('/', start), name.size());
        const std::string part = name.substr(start, end - start);
        if (part == "..") return "a name inside the data directory: no '..' components";
        if (part.empty() || part == ".")
            return "plain components separated by single '/' (no empty or '.' parts, "
                   "no trailing '/')";
        start = end + 1;
    }
    return "";
}

// Kept runs beside the run file: STEM.N.EXT and STEM.N.xdmf (io/run_file_keep.h).
bool kept_run_name(const std::string& path, const std::string& run_file) {
    const auto slash = run_file.find_last_of('/');
    const auto dot = run_file.find_last_of('.');
    const bool has_extension = dot != std::string::npos && dot > slash + 1;
    const std::string stem = has_extension ? run_file.substr(0, dot) : run_file;
    const std::string extension = has_extension ? run_file.substr(dot) : "";
    if (path.compare(0, stem.size() + 1, stem + ".") != 0) return false;
    std::size_t at = stem.size() + 1, digits = 0;
    while (at < path.size() && std::isdigit(static_cast<unsigned char>(path[at]))) ++at, ++digits;
    if (digits == 0) return false;
    const std::string rest = path.substr(at);
    return rest == extension || rest == ".xdmf";
}

// Opens `relative` beneath `root_fd` without following any symlink. Returns
// the descriptor, or -1 with errno (ELOOP or EXDEV for a symlink).
int open_beneath(int root_fd, const std::string& relative, int flags) {
#ifdef SYS_openat2
    // RESOLVE_NO_SYMLINKS refuses a symlink anywhere, the last part too
    // (O_NOFOLLOW would make an O_PATH open return the link itself).
    open_how how{};
    how.flags = static_cast<std::uint64_t>(flags | O_CLOEXEC);
    how.resolve = RESOLVE_BENEATH | RESOLVE_NO_SYMLINKS | RESOLVE_NO_MAGICLINKS;
    const long fd = ::syscall(SYS_openat2, root_fd, relative.c_str(), &how, sizeof how);
    if (fd >= 0 || errno != ENOSYS) return static_cast<int>(fd);
#endif
    // No openat2: one component at a time, none of them a symlink (the
    // lexical rules already refused "..", "." and absolute names).
    UniqueFd at(::fcntl(root_fd, F_DUPFD_CLOEXEC, 0));
    std::size_t start = 0;
    for (;;) {
        const std::size_t end = relative.find('/', start);
        const std::string part = relative.substr(start, end == std::string::npos ? end : end - start);
        const bool last = end == std::string::npos;
        struct stat st {};
        if (::fstatat(at.get(), part.c_str(), &st, AT_SYMLINK_NOFOLLOW) == 0 && S_ISLNK(st.st_mode)) {
            errno = ELOOP;
            return -1;
        }
        // O_NOFOLLOW still guards the moment between that look and the open.
        const int part_flags = last ? flags : O_PATH | O_DIRECTORY;
        UniqueFd next(::openat(at.get(), part.c_str(), part_flags | O_NOFOLLOW | O_CLOEXEC));
        if (!next) return -1;
        if (::fstat(next.get(), &st) == 0 && S_ISLNK(st.st_mode)) {
            errno = ELOOP;
            return -1;
        }
        if (last) return next.release();
        at = std::move(next);
        start = end + 1;
    }
}

const char* kNoSymlinks =
    "a name inside the data directory reached without symlinks (symlinks may not lead "
    "outside it, nor anywhere)";
}  // namespace

DataDir::DataDir(const std::string& root, const std::string& run_file) {
    std::error_code ec;
    const fs::path canonical = fs::canonical(root, ec);
    if (ec || !fs::is_directory(canonical))
        throw std::runtime_error("data directory " + root + " is not an existing directory");
    root_ = canonical.string();
    root_fd_ = std::make_shared<UniqueFd>(::open(root_.c_str(), O_PATH | O_DIRECTORY | O_CLOEXEC));
    if (!*root_fd_) throw std::runtime_error("data directory " + root + " cannot be opened");
    if (!run_file.empty()) run_file_ = fs::weakly_canonical(run_file).string();
}

namespace {
std::optional<v1::Error> common_checks(const std::string& root, const std::string& field,
                                       const std::string& name) {
    if (root.empty())
        return make_error("no_data_dir", field, name,
                          "nothing: this server has no data directory (start it with "
                          "--data-dir DIR or --run-file PATH)");
    if (const std::string rule = lexical_rule(name); !rule.empty())
        return refused(field, name, rule);
    return std::nullopt;
}
}  // namespace

std::variant<DataDir::WriteTarget, v1::Error> DataDir::open_for_write(
    const std::string& field, const std::string& name) const {
    if (auto e = common_checks(root_, field, name)) return *e;
    const auto slash = name.find_last_of('/');
    const std::string folder = slash == std::string::npos ? "" : name.substr(0, slash);
    const std::string last = slash == std::string::npos ? name : name.substr(slash + 1);
    WriteTarget target;
    target.name = last;
    target.folder = UniqueFd(folder.empty()
                                 ? ::fcntl(root_fd_->get(), F_DUPFD_CLOEXEC, 0)
                                 : open_beneath(root_fd_->get(), folder, O_PATH | O_DIRECTORY));
    if (!target.folder) {
        if (errno == ELOOP || errno == EXDEV) return refused(field, name, kNoSymlinks);
        return refused(field, name, "a name in an existing folder of the data directory");
    }
    struct stat st {};
    if (::fstatat(target.folder.get(), last.c_str(), &st, AT_SYMLINK_NOFOLLOW) == 0) {
        if (S_ISLNK(st.st_mode)) return refused(field, name, kNoSymlinks);
        if (!S_ISREG(st.st_mode))
            return refused(field, name, "a regular file or a new name (not a directory)");
    }
    // No symlink on the way, so the name's real path is the root and the name.
    const std::string real = root_ + "/" + name;
    if (!run_file_.empty() && (real == run_file_ || real == xdmf_path_for(run_file_) ||
                               real.rfind(xdmf_path_for(run_file_) + ".tmp", 0) == 0 ||
                               kept_run_name(real, run_file_)))
        return refused(field, name,
                       "any name but the run file's and its companions' (its XDMF file, earlier "
                       "runs kept as STEM.N.h5 and STEM.N.xdmf)");
    return target;
}

std::variant<UniqueFd, v1::Error> DataDir::open_for_read(const std::string& field,
                                                         const std::string& name) const {
    if (auto e = common_checks(root_, field, name)) return *e;
    UniqueFd fd(open_beneath(root_fd_->get(), name, O_RDONLY | O_NONBLOCK));  // a FIFO must not block
    if (!fd) {
        if (errno == ELOOP || errno == EXDEV) return refused(field, name, kNoSymlinks);
        if (errno == ENOENT || errno == ENOTDIR)
            return refused(field, name, "an existing file in the data directory");
        return refused(field, name, std::string("a readable file (") + std::strerror(errno) + ")");
    }
    struct stat st {};
    if (::fstat(fd.get(), &st) != 0 || !S_ISREG(st.st_mode))
        return refused(field, name, "a regular file");
    return fd;
}

}  // namespace gouge::service
