// Names a client gives Checkpoint and Restore stay inside the data
// directory: every escape we could think of is refused with the rule it
// broke, and a refused checkpoint writes nothing anywhere.
#include "service/data_dir.h"

#include <fcntl.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <chrono>
#include <thread>

#include "service_fixture.h"

namespace gouge::service {
namespace {
namespace fs = std::filesystem;

// A fresh tree: ROOT/data (the data directory, with sub/ and a run file) and
// ROOT/outside (a file and a folder it must not reach).
class DataDirTest : public ::testing::Test {
  protected:
    void SetUp() override {
        root_ = fs::path(testing::temp_dir()) /
                (testing::temp_name("datadir-") +
                 ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(root_);
        fs::create_directories(data() / "sub");
        fs::create_directories(outside());
        write(outside() / "secret.txt", "outside");
        write(data() / "run.h5", "run file");
        write(data() / "sub" / "inside.state", "inside");
        dir_ = DataDir(data().string(), (data() / "run.h5").string());
    }
    void TearDown() override { fs::remove_all(root_); }

    fs::path data() const { return root_ / "data"; }
    fs::path outside() const { return root_ / "outside"; }
    static void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

    enum class Use { write, read };
    // The rule text of a refusal, or "" if accepted.
    std::string refusal(const std::string& name, Use use) const {
        const v1::Error* e = nullptr;
        auto w = use == Use::write ? dir_.open_for_write("checkpoint.path", name)
                                   : std::variant<DataDir::WriteTarget, v1::Error>{};
        auto r = use == Use::read ? dir_.open_for_read("checkpoint.path", name)
                                  : std::variant<UniqueFd, v1::Error>{};
        e = use == Use::write ? std::get_if<v1::Error>(&w) : std::get_if<v1::Error>(&r);
        if (e) {
            EXPECT_EQ(e->field(), "checkpoint.path");
            EXPECT_EQ(e->value(), name.empty() ? "\"\"" : name);
            EXPECT_FALSE(e->allowed().empty());
            return e->code() + ": " + e->allowed();
        }
        return "";
    }

    fs::path root_;
    DataDir dir_;
};

TEST_F(DataDirTest, PlainNamesAndSubfoldersAreAccepted) {
    auto r = dir_.open_for_write("checkpoint.path", "a.state");
    ASSERT_TRUE(std::holds_alternative<DataDir::WriteTarget>(r));
    EXPECT_EQ(std::get<DataDir::WriteTarget>(r).name, "a.state");
    EXPECT_TRUE(std::get<DataDir::WriteTarget>(r).folder);
    EXPECT_EQ(refusal("sub/new.state", Use::write), "");
    EXPECT_EQ(refusal("sub/inside.state", Use::read), "");
    EXPECT_EQ(refusal("sub/inside.state", Use::write), "");  // may be replaced
    // No symlink is followed, not even one that stays inside: a link checked
    // and then swapped could lead anywhere.
    fs::create_symlink("sub", data() / "alias");
    fs::create_symlink("sub/inside.state", data() / "alias.state");
    for (const char* name : {"alias/inside.state", "alias.state"})
        for (Use use : {Use::write, Use::read})
            EXPECT_NE(refusal(name, use).find("reached without symlinks"), std::string::npos) << name;
}

TEST_F(DataDirTest, LexicalEscapesAreRefused) {
    const std::pair<std::string, std::string> cases[] = {
        {"/etc/passwd", "not an absolute path"},
        {(outside() / "secret.txt").string(), "not an absolute path"},
        {(data() / "a.state").string(), "not an absolute path"},  // even inside: names only
        {"../outside/secret.txt", "no '..' components"},
        {"..", "no '..' components"},
        {"sub/../../outside/secret.txt", "no '..' components"},
        {"sub/..", "no '..' components"},
        {"", "empty name"},
        {".", "no empty or '.' parts"},
        {"./a.state", "no empty or '.' parts"},
        {"sub//a.state", "no empty or '.' parts"},
        {"sub/", "no trailing '/'"},
        {std::string("a\0b", 3), "without NUL"},
        {std::string(2000, 'a'), "at most 1024 bytes"},
    };
    for (const auto& [name, rule] : cases)
        for (Use use : {Use::write, Use::read}) {
            const std::string why = refusal(name, use);
            EXPECT_NE(why.find("invalid_path"), std::string::npos) << name;
            EXPECT_NE(why.find(rule), std::string::npos) << name << " -> " << why;
        }
}

TEST_F(DataDirTest, SymlinksLeadingOutsideAreRefused) {
    fs::create_symlink(outside(), data() / "out");                   // a folder link
    fs::create_symlink(outside() / "secret.txt", data() / "s.state");  // a file link
    fs::create_symlink(outside() / "new.state", data() / "dangling");  // to a file not yet there
    fs::create_symlink("/", data() / "rootlink");
    fs::create_symlink("../../outside", data() / "sub" / "up");  // relative, two levels up
    for (const char* name : {"out/secret.txt", "out/new.state", "s.state", "dangling",
                             "rootlink/etc/passwd", "sub/up/secret.txt"})
        for (Use use : {Use::write, Use::read})
            EXPECT_NE(refusal(name, use).find("symlinks may not lead outside"), std::string::npos)
                << name;
}

TEST_F(DataDirTest, WhatMayNotBeWrittenOrRead) {
    EXPECT_NE(refusal("run.h5", Use::write).find("run file"), std::string::npos);
    // Nor its companions: the XDMF file, earlier runs kept beside it.
    for (const char* companion : {"run.xdmf", "run.xdmf.tmp", "run.1.h5", "run.12.h5", "run.3.xdmf"})
        EXPECT_NE(refusal(companion, Use::write).find("companions"), std::string::npos) << companion;
    EXPECT_EQ(refusal("run.x.h5", Use::write), "");
    EXPECT_EQ(refusal("run.1.state", Use::write), "");
    EXPECT_NE(refusal("sub", Use::write).find("not a directory"), std::string::npos);
    EXPECT_NE(refusal("nofolder/a.state", Use::write).find("existing folder"),
              std::string::npos);
    EXPECT_NE(refusal("missing.state", Use::read).find("existing file"),
              std::string::npos);
    EXPECT_NE(refusal("sub", Use::read).find("regular file"), std::string::npos);
    EXPECT_NE(DataDir().open_for_read("restore.path", "a.state").index(), 0u);
    EXPECT_NE(DataDir().open_for_write("checkpoint.path", "a.state").index(), 0u);
}

TEST_F(DataDirTest, CheckpointsLandInsideAndRefusalsWriteNothing) {
    Outputs none;
    ServiceInfo info;
    info.data_dir = dir_;
    Processor p(testing::small_world(), none, info);
    const std::uint64_t before = p.world().state_hash();
    auto checkpoint = [&](const std::string& name) {
        v1::Request r = testing::request();
        r.mutable_checkpoint()->set_path(name);
        return p.handle(r);
    };
    fs::create_symlink(outside(), data() / "out");
    for (const std::string& name : {std::string("../outside/x.state"), std::string("out/x.state"),
                                   (outside() / "x.state").string()}) {
        const v1::Reply reply = checkpoint(name);
        EXPECT_FALSE(reply.ok()) << name;
        EXPECT_EQ(reply.error().code(), "invalid_path");
    }
    EXPECT_FALSE(fs::exists(outside() / "x.state"));
    EXPECT_FALSE(fs::exists(outside() / "x.state.tmp"));

    // A symlink planted under the temporary's old, predictable name (the
    // state file's name, ".tmp." and the process id) is never touched: the
    // temporary's name is random and created with O_EXCL | O_NOFOLLOW.
    const std::string temporary = "a.state.tmp." + std::to_string(::getpid());
    fs::create_symlink(outside() / "secret.txt", data() / temporary);
    const v1::Reply saved = checkpoint("a.state");
    ASSERT_TRUE(saved.ok()) << saved.error().message();
    EXPECT_EQ(saved.checkpoint().path(), "a.state");
    std::ifstream secret(outside() / "secret.txt");
    std::string text;
    secret >> text;
    EXPECT_EQ(text, "outside");
    EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(data() / "a.state")));
    EXPECT_TRUE(fs::is_symlink(fs::symlink_status(data() / temporary)));
    // And nothing else is left behind.
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(data())) names.insert(e.path().filename().string());
    EXPECT_EQ(names, (std::set<std::string>{"a.state", "out", "run.h5", "sub", temporary}));

    v1::Request restore = testing::request();
    restore.mutable_restore()->set_path("a.state");
    EXPECT_TRUE(p.handle(restore).ok());
    EXPECT_EQ(p.world().state_hash(), before);
}

// A folder swapped for a symlink to outside (renameat2 RENAME_EXCHANGE, over
// and over) while clients checkpoint into it and restore from it: nothing is
// ever written outside, and what is restored is always the inside file.
TEST_F(DataDirTest, AFolderSwappedForASymlinkNeverLeadsOutside) {
    Outputs none;
    ServiceInfo info;
    info.data_dir = dir_;
    Processor p(testing::small_world(), none, info);
    auto checkpoint = [&](const std::string& name) {
        v1::Request r = testing::request();
        r.mutable_checkpoint()->set_path(name);
        return p.handle(r).ok();
    };
    auto restore = [&](const std::string& name) {
        v1::Request r = testing::request();
        r.mutable_restore()->set_path(name);
        return p.handle(r);
    };
    testing::run_steps(p, 20);
    ASSERT_TRUE(checkpoint("sub/x.state"));  // inside: state A
    const std::uint64_t inside = p.world().state_hash();
    testing::run_steps(p, 20);
    ASSERT_TRUE(checkpoint("decoy.state"));  // state B, moved outside as x.state
    fs::rename(data() / "decoy.state", outside() / "x.state");
    fs::create_symlink(outside(), data() / "swap");
    std::atomic<bool> done{false};
    std::thread swapper([&] {
        const std::string a = (data() / "sub").string(), b = (data() / "swap").string();
        while (!done.load()) {
            ::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE);
            // A pause now and then, so that neither side of the swap holds
            // the folder for nearly all of a slow (sanitised) build's rounds.
            std::this_thread::sleep_for(std::chrono::microseconds(20));
        }
    });
    // 300 rounds, and on until both sides of the swap were met (else the
    // test proves nothing), within 5000.
    int written = 0, restored = 0, rounds = 0;
    for (; rounds < 5000; ++rounds) {
        const bool both_met = written + restored > 0 && written + restored < 2 * rounds;
        if (rounds >= 300 && both_met) break;
        written += checkpoint("sub/y.state");
        const v1::Reply r = restore("sub/x.state");
        if (r.ok()) {
            ++restored;
            ASSERT_EQ(r.restore().state_hash(), inside) << "restored the file outside";
        }
    }
    done = true;
    swapper.join();
    EXPECT_FALSE(fs::exists(outside() / "y.state"));
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(outside())) names.insert(e.path().filename().string());
    EXPECT_EQ(names, (std::set<std::string>{"secret.txt", "x.state"}));
    // Both sides of the swap were met (else the test proved nothing).
    EXPECT_GT(written + restored, 0);
    EXPECT_LT(written + restored, 2 * rounds);
    std::printf("with the folder swapped: %d of %d checkpoints and %d of %d restores went "
                "through, all inside\n", written, rounds, restored, rounds);
}

}  // namespace
}  // namespace gouge::service
