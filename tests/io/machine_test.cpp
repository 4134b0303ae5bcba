// What the process may use of the machine (io/machine.h): the texts of the
// cgroup quota files and /proc/meminfo, and a fake cgroup tree whose quota
// caps the affinity mask.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "io/machine.h"

namespace gouge {
namespace {

using ::testing::HasSubstr;

TEST(CpuBudget, QuotaTexts) {
    EXPECT_EQ(cpu_max_quota("max 100000\n"), std::nullopt);
    EXPECT_EQ(cpu_max_quota("150000 100000\n"), 1.5);
    EXPECT_EQ(cpu_max_quota("200000 100000"), 2.0);
    EXPECT_EQ(cpu_max_quota(""), std::nullopt);
    EXPECT_EQ(cfs_quota("-1\n", "100000\n"), std::nullopt);
    EXPECT_EQ(cfs_quota("50000\n", "100000\n"), 0.5);
    EXPECT_EQ(mem_available_from("MemTotal: 100 kB\nMemFree: 10 kB\nMemAvailable:  2048 kB\n"), 2048.0 * 1024);
    EXPECT_EQ(mem_available_from("MemTotal: 100 kB\n"), std::nullopt);
}

// A fake cgroup tree: the quota of the process's cgroup or of an ancestor
// caps the affinity mask, rounded down, never below one CPU.
TEST(CpuBudget, CgroupQuotaCapsTheAffinityMask) {
    namespace fs = std::filesystem;
    const fs::path root = fs::temp_directory_path() / ("gouge-cgroup-" + std::to_string(::getpid()));
    fs::remove_all(root);
    auto write = [&](const fs::path& file, const std::string& text) {
        fs::create_directories(file.parent_path());
        std::ofstream(file) << text;
    };
    // v2: the quota sits on the parent of the process's cgroup.
    write(root / "v2" / "slurm" / "cpu.max", "100000 100000\n");
    write(root / "v2" / "slurm" / "job1" / "cpu.max", "max 100000\n");
    CpuBudget b = cpu_budget_from(4, "0::/slurm/job1\n", (root / "v2").string());
    EXPECT_EQ(b.cpus, 1);
    EXPECT_THAT(b.source, HasSubstr("cgroup's CPU quota"));
    EXPECT_THAT(b.source, HasSubstr("slurm/cpu.max"));
    // A quota above the mask leaves the mask.
    b = cpu_budget_from(1, "0::/slurm/job1\n", (root / "v2").string());
    EXPECT_EQ(b.cpus, 1);
    EXPECT_THAT(b.source, HasSubstr("affinity mask"));
    // 2.5 CPUs: two threads.
    write(root / "v2b" / "cpu.max", "250000 100000\n");
    EXPECT_EQ(cpu_budget_from(8, "0::/\n", (root / "v2b").string()).cpus, 2);
    // Half a CPU: still one thread.
    write(root / "v2c" / "cpu.max", "50000 100000\n");
    EXPECT_EQ(cpu_budget_from(8, "0::/\n", (root / "v2c").string()).cpus, 1);
    // v1, cpu and cpuacct mounted together.
    write(root / "v1" / "cpu,cpuacct" / "box" / "cpu.cfs_quota_us", "300000\n");
    write(root / "v1" / "cpu,cpuacct" / "box" / "cpu.cfs_period_us", "100000\n");
    b = cpu_budget_from(8, "4:memory:/box\n2:cpu,cpuacct:/box\n", (root / "v1").string());
    EXPECT_EQ(b.cpus, 3);
    EXPECT_THAT(b.source, HasSubstr("cpu.cfs_quota_us"));
    // No quota anywhere: the mask.
    b = cpu_budget_from(2, "0::/\n", (root / "none").string());
    EXPECT_EQ(b.cpus, 2);
    EXPECT_THAT(b.source, HasSubstr("the 2 CPUs of the process's affinity mask"));
    fs::remove_all(root);
}

}  // namespace
}  // namespace gouge
