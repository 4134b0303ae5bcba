#pragma once
// What this process may use of the machine, read from the operating system
// here so that the physics core never asks: the CPUs of its affinity mask
// (taskset, Slurm, a cpuset) capped by its cgroup's CPU quota, and the memory
// available. The parsers take the files' text, so tests need no cgroup.
#include <optional>
#include <string>

namespace gouge {

struct CpuBudget {
    int cpus = 1;        // CPUs the process may keep busy (at least 1)
    std::string source;  // where the count came from, for Info and logs
};

// The affinity mask's CPU count (sched_getaffinity), capped by a cgroup v2
// cpu.max or v1 cpu.cfs_quota_us/cfs_period_us quota on the process's cgroup
// or an ancestor of it, rounded down (at least 1): a quota of 1.5 CPUs runs
// two busy threads only part of the time, and the step's threads spin.
CpuBudget cpu_budget();

// The same from given text and files, for tests: `proc_self_cgroup` is the
// text of /proc/self/cgroup, `cgroup_root` the mount point (/sys/fs/cgroup).
CpuBudget cpu_budget_from(int affinity_cpus, const std::string& proc_self_cgroup, const std::string& cgroup_root);

// CPUs of a quota: cpu.max's text ("max 100000" or "150000 100000"), or v1's
// quota and period (quota -1: none). std::nullopt when there is no limit.
std::optional<double> cpu_max_quota(const std::string& cpu_max_text);
std::optional<double> cfs_quota(const std::string& quota_text, const std::string& period_text);

// MemAvailable of /proc/meminfo [bytes]; std::nullopt where it cannot be read.
std::optional<double> memory_available_bytes();
std::optional<double> mem_available_from(const std::string& meminfo_text);

// The peak resident memory of this process so far [bytes] (VmHWM; 0 if unknown).
double peak_resident_bytes();

}  // namespace gouge
