#include "io/machine.h"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

namespace gouge {

namespace {
std::optional<std::string> read_text(const std::string& path) {
    std::ifstream in(path);
    if (!in) return std::nullopt;
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

std::optional<double> positive_number(const std::string& text) {
    std::istringstream in(text);
    double x = 0;
    if (!(in >> x) || !(x > 0)) return std::nullopt;
    return x;
}

int affinity_cpus() {
    // The mask may be larger than cpu_set_t on machines with many CPUs: grow it.
    for (int size = 1024; size <= 1 << 16; size *= 4) {
        cpu_set_t* set = CPU_ALLOC(size);
        if (!set) break;
        const std::size_t bytes = CPU_ALLOC_SIZE(size);
        CPU_ZERO_S(bytes, set);
        const int status = sched_getaffinity(0, bytes, set);
        const int count = status == 0 ? CPU_COUNT_S(bytes, set) : 0;
        CPU_FREE(set);
        if (status == 0) return std::max(1, count);
    }
    const unsigned n = std::thread::hardware_concurrency();
    return n == 0 ? 1 : static_cast<int>(n);
}

// "/a/b" -> {"/a/b", "/a", ""}: a cgroup and its ancestors, as suffixes of the mount.
std::vector<std::string> self_and_ancestors(std::string path) {
    while (path.size() > 1 && path.back() == '/') path.pop_back();
    if (path == "/") path.clear();
    std::vector<std::string> out{path};
    while (!path.empty()) {
        path = path.substr(0, path.rfind('/'));
        out.push_back(path);
    }
    return out;
}

struct Quota {
    double cpus;
    std::string file;
};

void keep_lower(std::optional<Quota>& best, double cpus, const std::string& file) {
    if (!best || cpus < best->cpus) best = Quota{cpus, file};
}
}  // namespace

std::optional<double> cpu_max_quota(const std::string& text) {
    std::istringstream in(text);
    std::string quota, period;
    if (!(in >> quota >> period) || quota == "max") return std::nullopt;
    const auto q = positive_number(quota), p = positive_number(period);
    if (!q || !p) return std::nullopt;
    return *q / *p;
}

std::optional<double> cfs_quota(const std::string& quota_text, const std::string& period_text) {
    const auto q = positive_number(quota_text), p = positive_number(period_text);  // -1: no quota
    if (!q || !p) return std::nullopt;
    return *q / *p;
}

CpuBudget cpu_budget_from(int affinity, const std::string& proc_self_cgroup, const std::string& root) {
    std::optional<Quota> quota;
    std::istringstream lines(proc_self_cgroup);
    std::string line;
    while (std::getline(lines, line)) {
        // hierarchy-id:controllers:path
        const auto first = line.find(':'), second = line.find(':', first + 1);
        if (first == std::string::npos || second == std::string::npos) continue;
        const std::string hierarchy = line.substr(0, first);
        const std::string controllers = line.substr(first + 1, second - first - 1);
        const std::string path = line.substr(second + 1);
        if (hierarchy == "0" && controllers.empty()) {
            // cgroup v2, mounted at the root or, on hybrid systems, at unified/.
            for (const std::string& mount : {root, root + "/unified"})
                for (const std::string& dir : self_and_ancestors(path)) {
                    const std::string file = mount + dir + "/cpu.max";
                    if (auto text = read_text(file))
                        if (auto cpus = cpu_max_quota(*text)) keep_lower(quota, *cpus, file);
                }
            continue;
        }
        std::istringstream names(controllers);
        std::string name;
        bool cpu = false;
        while (std::getline(names, name, ',')) cpu |= name == "cpu";
        if (!cpu) continue;
        for (const std::string& mount : {root + "/" + controllers, root + "/cpu"})
            for (const std::string& dir : self_and_ancestors(path)) {
                const std::string file = mount + dir + "/cpu.cfs_quota_us";
                const auto q = read_text(file), p = read_text(mount + dir + "/cpu.cfs_period_us");
                if (q && p)
                    if (auto cpus = cfs_quota(*q, *p)) keep_lower(quota, *cpus, file);
            }
    }
    std::ostringstream source;
    source.precision(3);
    const int capped = quota ? std::max(1, static_cast<int>(std::floor(quota->cpus + 1e-9))) : affinity;
    if (quota && capped < affinity) {
        source << "the cgroup's CPU quota (" << quota->file << ": " << quota->cpus << " CPUs), below the "
               << affinity << " CPUs of the affinity mask";
        return {capped, source.str()};
    }
    source << "the " << affinity << " CPU" << (affinity == 1 ? "" : "s") << " of the process's affinity mask";
    if (quota) source << " (cgroup quota " << quota->cpus << " CPUs)";
    return {affinity, source.str()};
}

CpuBudget cpu_budget() {
    return cpu_budget_from(affinity_cpus(), read_text("/proc/self/cgroup").value_or(""), "/sys/fs/cgroup");
}

std::optional<double> mem_available_from(const std::string& meminfo) {
    std::istringstream lines(meminfo);
    std::string key;
    double kib = 0;
    while (lines >> key) {
        if (key == "MemAvailable:" && lines >> kib) return kib * 1024.0;
        lines.ignore(1 << 20, '\n');
    }
    return std::nullopt;
}

std::optional<double> memory_available_bytes() {
    const auto text = read_text("/proc/meminfo");
    return text ? mem_available_from(*text) : std::nullopt;
}

double peak_resident_bytes() {
    std::ifstream status("/proc/self/status");
    std::string key;
    while (status >> key) {
        if (key == "VmHWM:") {
            double kib = 0;
            status >> kib;
            return kib * 1024.0;
        }
        status.ignore(1 << 20, '\n');
    }
    return 0.0;
}

}  // namespace gouge
