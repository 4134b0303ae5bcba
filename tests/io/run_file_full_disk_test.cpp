// A full disk is found before a flush writes anything: RunFile::reserve
// fails (on a small tmpfs filled up; mounting needs root, else the test is
// skipped) and the file, flushed last when there was room, opens with every
// row as written. An abandoned file takes no more writes.
#include <gtest/gtest.h>

#include <sys/mount.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "io/run_file.h"

namespace gouge {
namespace {

struct Recording {
    explicit Recording(const std::string& name,
                       const std::filesystem::path& dir = std::filesystem::temp_directory_path())
        : path((dir / ("gouge-full-disk-" + std::to_string(::getpid()) + "-" + name + ".h5"))
                   .string()) {
        std::filesystem::remove(path);
        RunFileHeader header;
        header.scene_name = "full-disk-test";
        header.scene_json = "{}";
        header.dt = 0.01;
        file = std::make_unique<RunFile>(path, header);
    }
    ~Recording() { std::filesystem::remove(path); }
    void batch(int rows) {
        std::vector<Observables> series(rows);
        for (Observables& o : series) {
            step += 10;
            o.step = step, o.time = 0.01 * step, o.mu = 0.3 + 1e-6 * step, o.tau = 1e-4;
        }
        file->append_series(series);
        file->append_events({{step, 0.01 * step, "load_changed", "a detail", 1.0}});
        file->flush();
    }
    // Every row as batch() wrote it, and `rows` of them.
    void expect_rows(std::size_t rows) const {
        const std::vector<Observables> read = read_series(path);
        ASSERT_EQ(read.size(), rows);
        for (std::size_t r = 0; r < read.size(); ++r) {
            const long want = 10 * static_cast<long>(r + 1);
            ASSERT_EQ(read[r].step, want) << "row " << r;
            ASSERT_EQ(read[r].mu, 0.3 + 1e-6 * want) << "row " << r;
            ASSERT_EQ(read[r].tau, 1e-4) << "row " << r;
        }
    }
    std::string path;
    std::unique_ptr<RunFile> file;
    long step = 0;
};

// A tmpfs of `bytes`, unmounted (and its folder removed) when this ends.
struct SmallDisk {
    explicit SmallDisk(std::uint64_t bytes)
        : dir(std::filesystem::temp_directory_path() /
              ("gouge-small-disk-" + std::to_string(::getpid()))) {
        std::filesystem::create_directories(dir);
        const std::string options = "size=" + std::to_string(bytes);
        mounted = ::mount("tmpfs", dir.c_str(), "tmpfs", 0, options.c_str()) == 0;
    }
    ~SmallDisk() {
        if (mounted) ::umount2(dir.c_str(), MNT_DETACH);
        std::filesystem::remove_all(dir);
    }
    // Fills the disk but for about `left` bytes.
    void fill_but(std::uint64_t left) {
        struct statvfs st {};
        ::statvfs(dir.c_str(), &st);
        const std::uint64_t free = std::uint64_t(st.f_bavail) * st.f_frsize;
        std::ofstream filler(dir / "filler", std::ios::binary);
        const std::string block(4096, 'x');
        for (std::uint64_t n = 0; n + left + block.size() <= free; n += block.size())
            filler.write(block.data(), block.size());
    }
    std::filesystem::path dir;
    bool mounted = false;
};

TEST(RunFileFullDisk, NoRoomIsFoundBeforeAnythingIsWritten) {
    SmallDisk disk(2 << 20);
    if (!disk.mounted) GTEST_SKIP() << "cannot mount a tmpfs here (needs root)";
    {
        Recording r("reserve", disk.dir);
        for (int k = 0; k < 5; ++k) r.batch(400);
        ASSERT_GT(r.file->flushed_bytes(), 0u);
        disk.fill_but(60000);
        EXPECT_EQ(r.file->reserve(20000), RunFile::Reserve::reserved);
        EXPECT_EQ(r.file->reserve(200000), RunFile::Reserve::no_space);
        r.file->close();
        r.expect_rows(2000);
    }
}

TEST(RunFileFullDisk, AnAbandonedFileTakesNoMoreWrites) {
    Recording r("abandon");
    for (int k = 0; k < 3; ++k) r.batch(300);
    r.file->abandon();
    EXPECT_TRUE(r.file->abandoned());
    const auto size = std::filesystem::file_size(r.path);
    r.batch(300);  // dropped: the file is closed
    r.file->close();
    EXPECT_EQ(std::filesystem::file_size(r.path), size);
    r.expect_rows(900);
}

}  // namespace
}  // namespace gouge
