// Names a client gives Checkpoint and Restore stay inside the data
// directory: every escape we could think of is refused with the rule it
// broke, and a refused checkpoint writes nothing anywhere.
#include "service/data_dir.h"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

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

    // The rule text of a refusal, or "" if accepted.
    std::string refusal(const std::string& name, DataDir::Use use) const {
        auto r = dir_.resolve("checkpoint.path", name, use);
        if (auto* e = std::get_if<v1::Error>(&r)) {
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
    auto r = dir_.resolve("checkpoint.path", "a.state", DataDir::Use::write);
    ASSERT_TRUE(std::holds_alternative<std::string>(r));
    EXPECT_EQ(std::get<std::string>(r), (fs::canonical(data()) / "a.state").string());
    EXPECT_EQ(refusal("sub/new.state", DataDir::Use::write), "");
    EXPECT_EQ(refusal("sub/inside.state", DataDir::Use::read), "");
    // A symlink that stays inside is fine.
    fs::create_symlink("sub", data() / "alias");
    EXPECT_EQ(refusal("alias/inside.state", DataDir::Use::read), "");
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
        for (DataDir::Use use : {DataDir::Use::write, DataDir::Use::read}) {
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
        for (DataDir::Use use : {DataDir::Use::write, DataDir::Use::read})
            EXPECT_NE(refusal(name, use).find("symlinks may not lead outside"), std::string::npos)
                << name;
}

TEST_F(DataDirTest, WhatMayNotBeWrittenOrRead) {
    EXPECT_NE(refusal("run.h5", DataDir::Use::write).find("run file"), std::string::npos);
    EXPECT_NE(refusal("sub", DataDir::Use::write).find("not a directory"), std::string::npos);
    EXPECT_NE(refusal("nofolder/a.state", DataDir::Use::write).find("existing folder"),
              std::string::npos);
    EXPECT_NE(refusal("missing.state", DataDir::Use::read).find("existing file"),
              std::string::npos);
    EXPECT_NE(refusal("sub", DataDir::Use::read).find("regular file"), std::string::npos);
    EXPECT_NE(DataDir().resolve("restore.path", "a.state", DataDir::Use::read).index(), 0u);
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

    // A symlink planted under the temporary's name (the state file's name,
    // ".tmp." and the writing process's id) is replaced, not followed.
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
    EXPECT_FALSE(fs::exists(fs::symlink_status(data() / temporary)));

    v1::Request restore = testing::request();
    restore.mutable_restore()->set_path("a.state");
    EXPECT_TRUE(p.handle(restore).ok());
    EXPECT_EQ(p.world().state_hash(), before);
}

}  // namespace
}  // namespace gouge::service
