#include "service/data_dir.h"

#include <filesystem>
#include <stdexcept>
#include <system_error>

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

bool inside(const std::string& root, const std::string& path) {
    return path.size() > root.size() && path.compare(0, root.size(), root) == 0 &&
           path[root.size()] == '/';
}
}  // namespace

DataDir::DataDir(const std::string& root, const std::string& protected_file) {
    std::error_code ec;
    const fs::path canonical = fs::canonical(root, ec);
    if (ec || !fs::is_directory(canonical))
        throw std::runtime_error("data directory " + root + " is not an existing directory");
    root_ = canonical.string();
    if (!protected_file.empty()) protected_file_ = fs::weakly_canonical(protected_file).string();
}

std::variant<std::string, v1::Error> DataDir::resolve(const std::string& field,
                                                      const std::string& name, Use use) const {
    if (!configured())
        return make_error("no_data_dir", field, name,
                          "nothing: this server has no data directory (start it with "
                          "--data-dir DIR or --run-file PATH)");
    if (const std::string rule = lexical_rule(name); !rule.empty())
        return refused(field, name, rule);
    // Resolving follows every symlink on the way, so one that leads out of
    // the directory shows up as a path outside it.
    std::error_code ec;
    const fs::path joined = fs::path(root_) / name;
    const std::string real = fs::weakly_canonical(joined, ec).string();
    if (ec) return refused(field, name, "a name that resolves (" + ec.message() + ")");
    if (!inside(root_, real))
        return refused(field, name,
                       "a name inside the data directory: symlinks may not lead outside it");
    // What is left a symlink after resolving is one that points nowhere; its
    // target could be created outside later, so it is refused too.
    if (fs::is_symlink(fs::symlink_status(real, ec)))
        return refused(field, name,
                       "a name inside the data directory: symlinks may not lead outside it "
                       "(nor nowhere)");
    const fs::file_status status = fs::status(real, ec);
    if (use == Use::read) {
        if (!fs::exists(status)) return refused(field, name, "an existing file in the data directory");
        if (!fs::is_regular_file(status)) return refused(field, name, "a regular file");
    } else {
        if (fs::exists(status) && !fs::is_regular_file(status))
            return refused(field, name, "a regular file or a new name (not a directory)");
        if (!fs::is_directory(fs::path(real).parent_path()))
            return refused(field, name, "a name in an existing folder of the data directory");
        if (!protected_file_.empty() && real == protected_file_)
            return refused(field, name, "any name but the run file's");
    }
    return real;
}

}  // namespace gouge::service
