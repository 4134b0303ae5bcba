// The drained fluid model: P = P_inj everywhere, so a drained layer at
// (sigma_n, P_inj) is the dry layer at sigma' = sigma_n − P_inj, to rounding.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/observe.h"
#include "core/preparation/packing.h"
#include "test_support.h"

namespace gouge {
namespace {

constexpr double kSigma = 1e-3, kPinj = 4e-4, kTau = 1.5e-4;

// Prepared at the experiment's step, as every packing was before the
// preparation had its own: the control below is measured on this packing.
Scene scene(const char* fluid) {
    return parse_scene(std::string(R"({"grains": {"interior": 300, "aspect": 2.0, "seed": 5},
        "integration": {"c_dt": 0.2}, "load": {"sigma_n": 1e-3, "tau": 1.5e-4},
        "preparation": {"c_dt": 0.2})") +
                       fluid + "}");
}

// The two worlds sum the wall's normal load differently (−(sigma_n − P)·l
// against −sigma_n·l + P·l), a difference of one rounding that a sheared
// packing amplifies. So the comparison is with a control: the dry layer
// with sigma' changed by one part in 1e15. The drained layer may differ from
// the dry one by no more than 10 times what that rounding-sized change does
// (and the control must itself be small against the quantities, 1e-3 d̄).
TEST(FluidDrainedModel, IsTheDryLayerAtTheEffectiveStress) {
    const Scene dry = scene("");
    const Scene drained = scene(R"(, "fluid": {"model": "drained"})");
    const WorldState start = prepare_layer(dry).export_state();
    World a(dry, start), b(drained, start), c(dry, start);
    a.set_loads({kSigma - kPinj, kTau, 0.0});
    b.set_loads({kSigma, kTau, kPinj});
    c.set_loads({(kSigma - kPinj) * (1 + 1e-15), kTau, 0.0});
    a.run(3000);
    b.run(3000);
    c.run(3000);
    const Observables oa = observe(a), ob = observe(b), oc = observe(c);
    const double control = std::max({std::abs(oa.dilation - oc.dilation), std::abs(oa.slip - oc.slip), 1e-12});
    const double worst = std::max(std::abs(oa.dilation - ob.dilation), std::abs(oa.slip - ob.slip));
    test::report("drained vs dry at sigma', slip and dilation [d̄]", worst, 10 * control);
    test::report("control: dry with sigma' x (1 + 1e-15) [d̄]", control, 1e-3);
    EXPECT_LE(worst, 10 * control);
    EXPECT_LT(control, 1e-3);
    EXPECT_EQ(ob.top_pressure, kPinj);
    EXPECT_EQ(ob.mean_pressure, kPinj);
    EXPECT_EQ(b.pore_fluid(), nullptr) << "no grid is built";
}

TEST(FluidDrainedModel, UnknownModelIsRefusedNamingTheChoices) {
    try {
        scene(R"(, "fluid": {"model": "lumped"})");
        FAIL() << "an unknown model was accepted";
    } catch (const SceneError& e) {
        EXPECT_EQ(e.key(), "fluid.model");
        EXPECT_NE(std::string(e.what()).find("coupled"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("drained"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace gouge
