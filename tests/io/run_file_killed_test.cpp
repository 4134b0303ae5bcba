// A writer killed at any moment leaves a run file whose readers return only
// finished rows: every row as written, in order, and no series row after a
// command the journal lacks. The writer raises each group's committed count
// only after a flush of the rows it counts (RunFile::flush).
#include <gtest/gtest.h>

#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <random>
#include <thread>

#include "io/hdf5_handle.h"
#include "io/run_file.h"

namespace gouge {
namespace {

constexpr int kRowsPerBatch = 50;

std::string temp_path(const std::string& name) {
    return (std::filesystem::temp_directory_path() /
            ("gouge-killed-" + std::to_string(::getpid()) + "-" + name + ".h5"))
        .string();
}

RunFileHeader header() {
    RunFileHeader h;
    h.scene_name = "killed-writer-test";
    h.scene_json = "{}";
    h.dt = 0.01;
    return h;
}

double mu_at(long step) { return 0.3 + 1e-6 * static_cast<double>(step); }

// Batch b: one journal row (placed before the batch's series rows), then
// kRowsPerBatch series rows at steps 10, 20, ... and an event; then a flush.
void write_batch(RunFile& file, long b) {
    const long before = b * kRowsPerBatch;
    file.append_journal({{10 * before, 0.1 * before, static_cast<std::uint64_t>(b + 1), "set_load",
                          "{\"tau\": " + std::to_string(b) + "}", "", before, 0}});
    std::vector<Observables> series(kRowsPerBatch);
    for (int r = 0; r < kRowsPerBatch; ++r) {
        const long step = 10 * (before + r + 1);
        series[r].step = step, series[r].time = 0.01 * step, series[r].mu = mu_at(step);
    }
    file.append_series(series);
    file.append_events({{10 * before, 0.1 * before, "load_changed", "batch", 1.0}});
    file.flush();
}

// Every row as write_batch wrote it, and a journal row for every batch whose
// series rows were kept.
void expect_finished_rows(const std::string& path) {
    const std::vector<Observables> series = read_series(path);
    const std::vector<JournalRow> journal = read_journal(path);
    for (std::size_t r = 0; r < series.size(); ++r) {
        const long step = 10 * static_cast<long>(r + 1);
        ASSERT_EQ(series[r].step, step) << path << " row " << r;
        ASSERT_EQ(series[r].mu, mu_at(step)) << path << " row " << r;
    }
    const std::size_t batches_seen = (series.size() + kRowsPerBatch - 1) / kRowsPerBatch;
    ASSERT_GE(journal.size(), batches_seen) << path << ": a kept series row without its command";
    for (std::size_t k = 0; k < journal.size(); ++k)
        ASSERT_EQ(journal[k].series_rows, static_cast<long>(k) * kRowsPerBatch) << path;
}

TEST(KilledWriter, LeavesOnlyFinishedRowsWhereverItIsKilled) {
    std::mt19937 rng(7);
    // After its first batch is flushed the writer says so through a pipe, and
    // the kill comes 0–20 ms later: within a batch, within a flush or between,
    // on a loaded machine as on an idle one.
    std::uniform_int_distribution<int> after_us(0, 20000);
    for (int kill = 0; kill < 150; ++kill) {
        const std::string path = temp_path(std::to_string(kill));
        std::filesystem::remove(path);
        int ready[2];
        ASSERT_EQ(::pipe(ready), 0);
        const pid_t child = ::fork();
        ASSERT_GE(child, 0);
        if (child == 0) {
            ::close(ready[0]);
            RunFile file(path, header());
            write_batch(file, 0);
            const char byte = 1;
            if (::write(ready[1], &byte, 1) != 1) ::_exit(1);
            for (long b = 1;; ++b) write_batch(file, b);
        }
        ::close(ready[1]);
        char byte = 0;
        ASSERT_EQ(::read(ready[0], &byte, 1), 1) << "the writer died before its first flush";
        ::close(ready[0]);
        std::this_thread::sleep_for(std::chrono::microseconds(after_us(rng)));
        ::kill(child, SIGKILL);
        int status = 0;
        ::waitpid(child, &status, 0);
        expect_finished_rows(path);
        EXPECT_GE(read_series(path).size(), std::size_t(kRowsPerBatch)) << "the first flush's rows are kept";
        std::filesystem::remove(path);
    }
}

// Columns longer than the count (a kill between a flush of extents and the
// count's) and columns of unequal length: only the counted rows are read.
TEST(KilledWriter, RowsBeyondTheCountAreNotRead) {
    const std::string path = temp_path("beyond");
    std::filesystem::remove(path);
    {
        RunFile file(path, header());
        for (long b = 0; b < 2; ++b) write_batch(file, b);
    }
    {
        hdf5::Handle f(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
        for (const char* name : {"series/step", "series/mu", "journal/command"}) {
            hdf5::Handle set(H5Dopen2(f, name, H5P_DEFAULT), H5Dclose);
            const hsize_t longer = 3 * kRowsPerBatch + 7;  // zero-filled beyond what was written
            ASSERT_GE(H5Dset_extent(set, &longer), 0) << name;
        }
    }
    EXPECT_EQ(read_series(path).size(), 2u * kRowsPerBatch);
    EXPECT_EQ(read_journal(path).size(), 2u);
    expect_finished_rows(path);

    // Files from before the count: the rows every column holds.
    {
        hdf5::Handle f(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
        for (const char* group : {"series", "journal"}) {
            hdf5::Handle g(H5Gopen2(f, group, H5P_DEFAULT), H5Gclose);
            ASSERT_GE(H5Adelete(g, hdf5::kCommittedRows), 0) << group;
        }
        hdf5::Handle set(H5Dopen2(f, "series/tau", H5P_DEFAULT), H5Dclose);
        const hsize_t shorter = kRowsPerBatch - 3;
        ASSERT_GE(H5Dset_extent(set, &shorter), 0);
        hdf5::Handle request(H5Dopen2(f, "journal/request", H5P_DEFAULT), H5Dclose);
        const hsize_t one = 1;
        ASSERT_GE(H5Dset_extent(request, &one), 0);
    }
    EXPECT_EQ(read_series(path).size(), kRowsPerBatch - 3u);
    EXPECT_EQ(read_journal(path).size(), 1u);
    expect_finished_rows(path);
    std::filesystem::remove(path);
}

}  // namespace
}  // namespace gouge
