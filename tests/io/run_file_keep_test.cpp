// An existing run file is never truncated: a new run keeps it (and its XDMF
// companion) under the first free numbered name, byte for byte, and RunFile
// refuses to create over a file unless told to overwrite.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/run_file.h"
#include "io/run_file_keep.h"
#include "io/xdmf.h"

namespace gouge {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
    const fs::path dir = fs::temp_directory_path() /
                         ("gouge-run-file-keep-" + std::to_string(::getpid()) + "-" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

std::string bytes_of(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

RunFileHeader header() {
    RunFileHeader h;
    h.scene_name = "keep-test";
    h.scene_json = "{}";
    h.dt = 0.01;
    h.gouge_version = "test";
    return h;
}

// A run file with `rows` series rows and one snapshot (so an XDMF beside it).
void record(const std::string& path, int rows) {
    RunFile file(path, header());
    std::vector<Observables> series(rows);
    for (int k = 0; k < rows; ++k) series[k].step = 10 * k, series[k].mu = 0.1 * k;
    file.append_series(series);
    SnapshotColumns s;
    s.step = 7;
    s.id = {0, 1};
    s.kind = {0, 0};
    s.columns["x"] = {0.5, 1.5};
    file.write_snapshot(s);
    file.close();
}

TEST(RunFileKeep, NothingThereNothingMoved) {
    const fs::path dir = fresh_dir("none");
    const KeptRunFile kept = keep_existing_run_file((dir / "run.h5").string());
    EXPECT_EQ(kept.run_file, "");
    EXPECT_EQ(kept.xdmf, "");
    EXPECT_TRUE(fs::is_empty(dir));
}

TEST(RunFileKeep, EarlierRunsAreKeptUnderNumberedNames) {
    const fs::path dir = fresh_dir("kept");
    const std::string path = (dir / "run.h5").string();
    record(path, 17);
    const std::string first = bytes_of(path);
    const KeptRunFile kept = keep_existing_run_file(path);
    EXPECT_EQ(kept.run_file, (dir / "run.1.h5").string());
    EXPECT_EQ(kept.xdmf, (dir / "run.1.xdmf").string());
    EXPECT_FALSE(fs::exists(path));
    EXPECT_FALSE(fs::exists(xdmf_path_for(path)));
    EXPECT_EQ(bytes_of(kept.run_file), first);  // moved, not rewritten
    EXPECT_EQ(read_series(kept.run_file).size(), 17u);
    // The kept XDMF names the kept file, not the new one that takes the name.
    const std::string xdmf = bytes_of(kept.xdmf);
    EXPECT_NE(xdmf.find(">run.1.h5:/snapshots/"), std::string::npos) << xdmf;
    EXPECT_EQ(xdmf.find(">run.h5:/"), std::string::npos) << xdmf;

    record(path, 3);  // the second run
    const KeptRunFile again = keep_existing_run_file(path);
    EXPECT_EQ(again.run_file, (dir / "run.2.h5").string());
    EXPECT_EQ(read_series(again.run_file).size(), 3u);
    EXPECT_EQ(read_series(kept.run_file).size(), 17u);  // the first is untouched
}

TEST(RunFileKeep, ANumberTakenByAnyFileIsSkipped) {
    const fs::path dir = fresh_dir("taken");
    const std::string path = (dir / "run.h5").string();
    std::ofstream(dir / "run.1.h5") << "not ours";
    std::ofstream(dir / "run.2.xdmf") << "not ours either";
    record(path, 5);
    const KeptRunFile kept = keep_existing_run_file(path);
    EXPECT_EQ(kept.run_file, (dir / "run.3.h5").string());
    EXPECT_EQ(bytes_of(dir / "run.1.h5"), "not ours");
    EXPECT_EQ(bytes_of(dir / "run.2.xdmf"), "not ours either");
}

TEST(RunFileKeep, RunFileRefusesAnExistingFileUnlessToldToOverwrite) {
    const fs::path dir = fresh_dir("refuse");
    const std::string path = (dir / "run.h5").string();
    record(path, 9);
    const std::string before = bytes_of(path);
    try {
        RunFile again(path, header());
        FAIL() << "an existing run file was opened for writing";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("--overwrite-run-file"), std::string::npos) << e.what();
    }
    EXPECT_EQ(bytes_of(path), before);
    EXPECT_EQ(read_series(path).size(), 9u);
    {
        RunFile replaced(path, header(), RunFile::Existing::overwrite);
    }
    EXPECT_EQ(read_series(path).size(), 0u);
}

}  // namespace
}  // namespace gouge
