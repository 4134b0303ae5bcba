// Refused input: every error names the field, the value and what is allowed,
// and a refused command leaves the state untouched.
#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "service/protocol.h"
#include "service/validate.h"
#include "service_fixture.h"

namespace gouge::service {
namespace {
using testing::request;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(Envelope, RandomBytesAreRefusedOrParseHarmlessly) {
    std::mt19937 rng(7);
    int refused = 0;
    for (int k = 0; k < 2000; ++k) {
        std::string bytes(1 + rng() % 200, '\0');
        for (char& c : bytes) c = static_cast<char>(rng());
        v1::Reply error;
        if (!parse_request(bytes.data(), bytes.size(), error)) {
            ++refused;
            EXPECT_FALSE(error.ok());
            EXPECT_FALSE(error.error().code().empty());
        }
    }
    EXPECT_GT(refused, 1900);
}

TEST(Envelope, OversizedMessageNamesItsSize) {
    const std::string big(kMaxRequestBytes + 1, 'x');
    v1::Reply error;
    EXPECT_FALSE(parse_request(big.data(), big.size(), error));
    EXPECT_EQ(error.error().code(), "bad_message");
    EXPECT_EQ(error.error().value(), std::to_string(big.size()) + " bytes");
}

TEST(Envelope, TruncatedMessageIsRefused) {
    v1::Request r = request();
    r.mutable_checkpoint()->set_path("/tmp/some/long/path/to/a/checkpoint.state");
    const std::string bytes = r.SerializeAsString();
    v1::Reply error;
    EXPECT_FALSE(parse_request(bytes.data(), bytes.size() - 5, error));
    EXPECT_EQ(error.error().code(), "bad_message");
}

TEST(Envelope, WrongProtocolVersion) {
    v1::Request r = request(42);
    r.set_protocol(99);
    r.mutable_info();
    const std::string bytes = r.SerializeAsString();
    v1::Reply error;
    EXPECT_FALSE(parse_request(bytes.data(), bytes.size(), error));
    EXPECT_EQ(error.error().code(), "wrong_protocol");
    EXPECT_EQ(error.error().field(), "protocol");
    EXPECT_EQ(error.error().value(), "99");
    EXPECT_EQ(error.error().allowed(), "1");
    EXPECT_EQ(error.request_id(), 42u);
}

TEST(Envelope, MissingOrUnknownCommand) {
    v1::Request r = request();
    std::string bytes = r.SerializeAsString();
    bytes += std::string("\xfa\x06\x00", 3);  // field 111 (not a command), empty bytes
    v1::Reply error;
    EXPECT_FALSE(parse_request(bytes.data(), bytes.size(), error));
    EXPECT_EQ(error.error().code(), "unknown_command");
}

const Scene& scene(const char* json) {
    static std::map<std::string, Scene> parsed;
    auto it = parsed.find(json);
    if (it == parsed.end()) it = parsed.emplace(json, parse_scene(json)).first;
    return it->second;
}
ValidationContext dry() { return {Loads{1e-3, 2e-4, 0}, &scene(R"({"name": "dry"})"), 0.1}; }
ValidationContext wet() { return {Loads{1e-3, 2e-4, 1e-4}, &scene(R"({"name": "wet", "fluid": {}})"), 0.1}; }
ValidationContext wet_may_open() {
    return {Loads{1e-3, 2e-4, 1e-4}, &scene(R"({"name": "open", "fluid": {"allow_opening": true}})"), 0.1};
}

TEST(SetLoad, NonFiniteValuesNameTheField) {
    for (double bad : {kNaN, kInf, -kInf}) {
        v1::SetLoadRequest r;
        r.set_tau(bad);
        auto e = validate_set_load(r, dry());
        ASSERT_TRUE(e);
        EXPECT_EQ(e->field(), "set_load.tau");
        EXPECT_EQ(e->allowed(), "a finite number");
        EXPECT_EQ(e->value(), number_text(bad));
    }
    v1::SetLoadRequest r;
    r.set_sigma_n(1e-3);
    r.set_ramp(kNaN);
    EXPECT_EQ(validate_set_load(r, dry())->field(), "set_load.ramp");
}

TEST(SetLoad, OutOfRangeLoads) {
    v1::SetLoadRequest negative;
    negative.set_sigma_n(-1e-3);
    auto e = validate_set_load(negative, dry());
    ASSERT_TRUE(e);
    EXPECT_EQ(e->field(), "set_load.sigma_n");
    EXPECT_EQ(e->value(), "-0.001");
    EXPECT_NE(e->allowed().find("0 < sigma_n"), std::string::npos);

    v1::SetLoadRequest high_tau;
    high_tau.set_tau(2e-3);
    EXPECT_EQ(validate_set_load(high_tau, dry())->field(), "set_load.tau");

    v1::SetLoadRequest dry_pressure;
    dry_pressure.set_p_inj(1e-4);
    EXPECT_EQ(validate_set_load(dry_pressure, dry())->field(), "set_load.p_inj");

    v1::SetLoadRequest unloaded;
    unloaded.set_p_inj(1e-3);
    e = validate_set_load(unloaded, wet());
    ASSERT_TRUE(e);
    EXPECT_EQ(e->field(), "set_load.p_inj");
    EXPECT_NE(e->allowed().find("p_inj < sigma_n"), std::string::npos);
    unloaded.set_allow_p_inj_at_or_above_sigma_n(true);
    // The request flag alone is not enough: the scene must allow opening too.
    EXPECT_TRUE(validate_set_load(unloaded, wet()));
    EXPECT_FALSE(validate_set_load(unloaded, wet_may_open()));

    // Lowering sigma_n below the pressure in force is refused on sigma_n.
    v1::SetLoadRequest low_sigma;
    low_sigma.set_sigma_n(0.5e-4);
    low_sigma.set_tau(0);
    EXPECT_EQ(validate_set_load(low_sigma, wet())->field(), "set_load.sigma_n");

    v1::SetLoadRequest fine;
    fine.set_tau(3e-4);
    fine.set_ramp(10);
    EXPECT_FALSE(validate_set_load(fine, dry()));
}

TEST(Run, Arguments) {
    v1::RunRequest nothing;
    EXPECT_EQ(validate_run(nothing, dry())->field(), "run");
    v1::RunRequest negative;
    negative.set_steps(-5);
    EXPECT_EQ(validate_run(negative, dry())->field(), "run.steps");
    v1::RunRequest nan_duration;
    nan_duration.set_duration(kNaN);
    EXPECT_EQ(validate_run(nan_duration, dry())->field(), "run.duration");
    v1::RunRequest bad_kind;
    bad_kind.add_until()->set_kind(static_cast<v1::Condition::Kind>(77));
    EXPECT_EQ(validate_run(bad_kind, dry())->field(), "run.until[0].kind");
    v1::RunRequest bad_window;
    bad_window.add_until()->set_kind(v1::Condition::ARREST);
    bad_window.mutable_until(0)->set_window(-1);
    EXPECT_EQ(validate_run(bad_window, dry())->field(), "run.until[0].window");
}

TEST(Processor, RefusedCommandsLeaveTheStateUntouched) {
    Outputs none;
    Processor p(testing::small_world(), none, testing::with_data_dir());
    testing::run_steps(p, 50);
    const std::uint64_t before = p.world().state_hash();
    const Loads loads = p.world().loads();

    v1::Request bad_load = request();
    bad_load.mutable_set_load()->set_sigma_n(kNaN);
    v1::Request bad_restore = request();
    bad_restore.mutable_restore()->set_path("nonexistent/dir/checkpoint.state");
    v1::Request bad_checkpoint = request();
    bad_checkpoint.mutable_checkpoint()->set_path("/nonexistent/dir/checkpoint.state");
    v1::Request bad_stream = request();
    bad_stream.mutable_stream()->set_every(-3);
    for (const v1::Request& r : {bad_load, bad_restore, bad_checkpoint, bad_stream}) {
        const v1::Reply reply = p.handle(r);
        EXPECT_FALSE(reply.ok());
        EXPECT_FALSE(reply.error().field().empty());
        EXPECT_EQ(reply.step(), 50);
    }
    EXPECT_EQ(p.handle(bad_restore).error().code(), "invalid_path");
    EXPECT_EQ(p.world().state_hash(), before);
    EXPECT_EQ(p.world().loads().tau, loads.tau);
    EXPECT_EQ(p.world().loads().sigma_n, loads.sigma_n);
}

}  // namespace
}  // namespace gouge::service
