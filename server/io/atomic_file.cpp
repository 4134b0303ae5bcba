#include "io/atomic_file.h"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace gouge {

UniqueFd::~UniqueFd() {
    if (fd_ >= 0) ::close(fd_);
}

UniqueFd& UniqueFd::operator=(UniqueFd&& o) noexcept {
    if (this != &o) {
        if (fd_ >= 0) ::close(fd_);
        fd_ = o.release();
    }
    return *this;
}

namespace {
std::string random_suffix() {
    unsigned char bytes[8];
    std::size_t got = 0;
    while (got < sizeof bytes) {
        const ssize_t n = ::getrandom(bytes + got, sizeof bytes - got, 0);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) throw std::runtime_error(std::string("getrandom: ") + std::strerror(errno));
        got += static_cast<std::size_t>(n);
    }
    static const char* hex = "0123456789abcdef";
    std::string s;
    for (unsigned char b : bytes) s += hex[b >> 4], s += hex[b & 15];
    return s;
}

[[noreturn]] void fail(const std::string& what, const std::string& shown) {
    throw std::runtime_error(what + " " + shown + " (" + std::strerror(errno) + ")");
}
}  // namespace

void write_file_atomically(int folder_fd, const std::string& name, const std::string& bytes,
                           const std::string& shown) {
    std::string temporary;
    UniqueFd out;
    for (int attempt = 0; attempt < 8 && !out; ++attempt) {
        temporary = name + ".tmp." + random_suffix();
        out = UniqueFd(::openat(folder_fd, temporary.c_str(),
                                O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666));
        if (!out && errno != EEXIST) fail("cannot create a temporary for", shown);
    }
    if (!out) fail("cannot create a temporary for", shown);
    auto discard = [&](const char* what) {
        const int saved = errno;
        ::unlinkat(folder_fd, temporary.c_str(), 0);
        errno = saved;
        fail(what, shown);
    };
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(out.get(), bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) discard("error while writing");
        done += static_cast<std::size_t>(n);
    }
    if (::fsync(out.get()) != 0) discard("error while writing");
    if (::close(out.release()) != 0) discard("error while writing");
    if (::renameat(folder_fd, temporary.c_str(), folder_fd, name.c_str()) != 0)
        discard("cannot rename the temporary of");
}

void write_file_atomically(const std::string& path, const std::string& bytes) {
    const auto slash = path.find_last_of('/');
    const std::string folder = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
    const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
    UniqueFd dir(::open(folder.c_str(), O_PATH | O_DIRECTORY | O_CLOEXEC));
    if (!dir) fail("cannot open the folder of", path);
    write_file_atomically(dir.get(), name, bytes, path);
}

}  // namespace gouge
