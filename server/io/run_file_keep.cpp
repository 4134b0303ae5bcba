#include "io/run_file_keep.h"

#include <fcntl.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "io/xdmf.h"

namespace gouge {

namespace {
bool exists(const std::string& path) {
    struct stat st {};
    return ::lstat(path.c_str(), &st) == 0;
}

// Renames without ever replacing `to`; false if `to` exists.
bool rename_no_replace(const std::string& from, const std::string& to) {
    if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) == 0)
        return true;
    if (errno == EEXIST) return false;
    if (errno == EINVAL || errno == ENOSYS) {  // a file system without RENAME_NOREPLACE
        if (::link(from.c_str(), to.c_str()) != 0) {
            if (errno == EEXIST) return false;
            throw std::runtime_error("cannot keep " + from + " as " + to + ": " +
                                     std::strerror(errno));
        }
        ::unlink(from.c_str());
        return true;
    }
    throw std::runtime_error("cannot keep " + from + " as " + to + ": " + std::strerror(errno));
}

std::string base_name(const std::string& path) {
    const auto slash = path.find_last_of('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

// "dir/run.h5" -> ("dir/run", ".h5"); no extension -> (path, "").
std::pair<std::string, std::string> split_extension(const std::string& path) {
    const auto slash = path.find_last_of('/');
    const auto dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash) ||
        dot == (slash == std::string::npos ? 0 : slash + 1))
        return {path, ""};
    return {path.substr(0, dot), path.substr(dot)};
}

// The kept XDMF file must point at the kept run file, not at the new one
// that takes the old name.
void repoint_xdmf(const std::string& xdmf, const std::string& old_h5, const std::string& new_h5) {
    std::ifstream in(xdmf);
    std::stringstream text;
    text << in.rdbuf();
    std::string s = text.str();
    const std::string from = ">" + old_h5 + ":/", to = ">" + new_h5 + ":/";
    for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
        s.replace(at, from.size(), to);
    const std::string temporary = xdmf + ".tmp";
    {
        std::ofstream out(temporary, std::ios::trunc);
        out << s;
        if (!out) throw std::runtime_error("cannot write " + temporary);
    }
    if (std::rename(temporary.c_str(), xdmf.c_str()) != 0)
        throw std::runtime_error("cannot rename " + temporary + " to " + xdmf);
}
}  // namespace

KeptRunFile keep_existing_run_file(const std::string& path) {
    KeptRunFile kept;
    if (!exists(path)) return kept;
    const auto [stem, extension] = split_extension(path);
    for (int n = 1; n < 100000; ++n) {
        const std::string candidate = stem + "." + std::to_string(n) + extension;
        const std::string candidate_xdmf = stem + "." + std::to_string(n) + ".xdmf";
        // The companion's name must be free too, so that the pair keeps one N.
        if (exists(candidate_xdmf)) continue;
        if (!rename_no_replace(path, candidate)) continue;
        kept.run_file = candidate;
        const std::string xdmf = xdmf_path_for(path);
        if (xdmf != path && exists(xdmf) && rename_no_replace(xdmf, candidate_xdmf)) {
            kept.xdmf = candidate_xdmf;
            repoint_xdmf(candidate_xdmf, base_name(path), base_name(candidate));
        }
        return kept;
    }
    throw std::runtime_error("cannot keep " + path + ": no free name " + stem + ".N" + extension);
}

}  // namespace gouge
