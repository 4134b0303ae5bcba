// What each role may send: observe < steer < admin, every command placed.
#include "service/roles.h"

#include "service_fixture.h"

namespace gouge::service {
namespace {

v1::Request with(const char* command) {
    v1::Request r = testing::request();
    const auto* field = v1::Request::descriptor()->FindFieldByName(command);
    EXPECT_NE(field, nullptr) << command;
    r.GetReflection()->MutableMessage(&r, field);
    return r;
}

TEST(Roles, EveryCommandHasTheRoleTheDesignGivesIt) {
    const std::pair<const char*, Role> table[] = {
        {"info", Role::observe},     {"query", Role::observe},  {"snapshot", Role::observe},
        {"stream", Role::observe},   {"set_load", Role::steer}, {"run", Role::steer},
        {"pause", Role::steer},      {"resume", Role::steer},   {"stop", Role::steer},
        {"checkpoint", Role::admin}, {"restore", Role::admin},  {"shutdown", Role::admin}};
    // Every command of the protocol is in the table (a new one must be placed).
    const auto* oneof = v1::Request::descriptor()->FindOneofByName("command");
    ASSERT_NE(oneof, nullptr);
    EXPECT_EQ(oneof->field_count(), static_cast<int>(std::size(table)));
    for (const auto& [command, role] : table) EXPECT_EQ(role_needed(with(command)), role) << command;
}

TEST(Roles, BeyondTheRoleIsForbiddenNamingTheRoleNeeded) {
    const auto e = check_role(with("set_load"), Role::observe, "carol");
    ASSERT_TRUE(e);
    EXPECT_EQ(e->code(), "forbidden");
    EXPECT_EQ(e->field(), "set_load");
    EXPECT_EQ(e->value(), "key carol has role observe");
    EXPECT_NE(e->allowed().find("role steer or above"), std::string::npos);
    const auto admin = check_role(with("shutdown"), Role::steer, "bob");
    ASSERT_TRUE(admin);
    EXPECT_NE(admin->allowed().find("role admin"), std::string::npos);
    EXPECT_FALSE(check_role(with("query"), Role::observe, "carol"));
    EXPECT_FALSE(check_role(with("run"), Role::steer, "bob"));
    EXPECT_FALSE(check_role(with("restore"), Role::admin, "root"));
}

TEST(Roles, UserIdsCarryRoleAndName) {
    const auto c = parse_user_id(user_id(Role::steer, "alice"));
    ASSERT_TRUE(c);
    EXPECT_EQ(c->role, Role::steer);
    EXPECT_EQ(c->key_name, "alice");
    EXPECT_FALSE(parse_user_id(""));
    EXPECT_FALSE(parse_user_id("alice"));
    EXPECT_FALSE(parse_user_id("root/alice"));
    EXPECT_EQ(parse_role("admin"), Role::admin);
    EXPECT_FALSE(parse_role("Admin"));
}

}  // namespace
}  // namespace gouge::service
