// Key files: safe modes, no silent overwrite, role folders, bad files named.
#include "service/curve_keys.h"

#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "service_fixture.h"

namespace gouge::service {
namespace {
namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
    const fs::path dir = fs::path(testing::temp_dir()) / testing::temp_name(name);
    fs::remove_all(dir);
    return dir;
}

mode_t mode_of(const fs::path& p) {
    struct stat st {};
    ::stat(p.c_str(), &st);
    return st.st_mode & 0777;
}

TEST(CurveKeys, CurveIsAvailableHere) { EXPECT_TRUE(curve_available()); }

TEST(CurveKeys, KeygenWritesASecretOnlyTheOwnerReads) {
    const fs::path dir = fresh_dir("keygen");
    const std::string pub = write_key_pair(dir.string(), "server");
    EXPECT_EQ(pub.size(), 40u);
    EXPECT_EQ(mode_of(dir / "server.key_secret"), 0600u);
    EXPECT_EQ(mode_of(dir / "server.key"), 0644u);
    const KeyPair pair = read_secret_key((dir / "server.key_secret").string());
    EXPECT_EQ(pair.public_z85, pub);
    EXPECT_EQ(read_public_key((dir / "server.key").string()), pub);
    EXPECT_THROW(write_key_pair(dir.string(), "server"), std::runtime_error);  // no overwrite
    EXPECT_EQ(read_public_key((dir / "server.key").string()), pub);
    EXPECT_THROW(write_key_pair(dir.string(), "../escape"), std::runtime_error);
    fs::remove_all(dir);
}

TEST(CurveKeys, AReadableSecretIsRefused) {
    const fs::path dir = fresh_dir("readable");
    write_key_pair(dir.string(), "server");
    ::chmod((dir / "server.key_secret").c_str(), 0640);
    try {
        read_secret_key((dir / "server.key_secret").string());
        ADD_FAILURE() << "a group-readable secret key was accepted";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("chmod 600"), std::string::npos);
    }
    fs::remove_all(dir);
}

TEST(CurveKeys, RoleFoldersListClientsAndTheHighestRoleWins) {
    const fs::path dir = fresh_dir("roles");
    const std::string carol = write_key_pair((dir / "observe").string(), "carol");
    const std::string bob = write_key_pair((dir / "steer").string(), "bob");
    fs::create_directories(dir / "admin");
    fs::copy_file(dir / "steer" / "bob.key", dir / "admin" / "bob.key");
    fs::remove(dir / "observe" / "carol.key_secret");  // secrets are not keys to list
    auto allowed = read_allowed_keys(dir.string());
    ASSERT_EQ(allowed.size(), 2u);
    std::map<std::string, Role> by_name;
    for (const auto& [key, who] : allowed) by_name[who.name] = who.role;
    EXPECT_EQ(by_name.at("carol"), Role::observe);
    EXPECT_EQ(by_name.at("bob"), Role::admin);

    std::ofstream(dir / "steer" / "broken.key") << "public-key = not-a-key\n";
    try {
        read_allowed_keys(dir.string());
        ADD_FAILURE() << "a broken key file was accepted";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("broken.key"), std::string::npos);
    }
    EXPECT_EQ(read_allowed_keys(dir.string(), /*skip_bad=*/true).size(), 2u);
    (void)carol;
    (void)bob;
    fs::remove_all(dir);
}

}  // namespace
}  // namespace gouge::service
