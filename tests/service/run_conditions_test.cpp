// Conditions are checked after every step, so a run takes at most 16 of
// them: 40,000 cut the step rate to a fifth. The refusal names the field
// and the bound; 16 are accepted.
#include "service/validate.h"
#include "service_fixture.h"

namespace gouge::service {
namespace {

v1::Request run_until(int conditions) {
    v1::Request r = testing::request();
    r.mutable_run()->set_steps(100);
    for (int k = 0; k < conditions; ++k)
        r.mutable_run()->add_until()->set_kind(v1::Condition::VELOCITY_ABOVE);
    return r;
}

TEST(RunConditions, AtMostSixteenPerRun) {
    Outputs none;
    Processor p(testing::small_world(), none);
    const v1::Reply refused = p.handle(run_until(kMaxConditions + 1));
    ASSERT_FALSE(refused.ok());
    EXPECT_EQ(refused.error().field(), "run.until");
    EXPECT_EQ(refused.error().value(), "17 conditions");
    EXPECT_NE(refused.error().allowed().find("at most 16"), std::string::npos);
    EXPECT_FALSE(p.wants_to_step());  // nothing started
    EXPECT_FALSE(p.handle(run_until(40000)).ok());
    EXPECT_TRUE(p.handle(run_until(kMaxConditions)).ok());
}

}  // namespace
}  // namespace gouge::service
