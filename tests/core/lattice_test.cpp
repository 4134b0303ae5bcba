// The lattice layout (grains.layout "lattice"): equal discs in hexagonal rows
// between rows of equal wall discs, an elastic skeleton with no rattlers for
// checking the fluid's numerics apart from granular rearrangement.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/fluid/pore_fluid.h"
#include "core/observe.h"
#include "core/preparation/packing.h"
#include "test_support.h"

namespace gouge {
namespace {

nlohmann::json lattice_scene(int interior) {
    return {{"name", "lattice"},
            {"grains", {{"interior", interior}, {"aspect", 1.0}, {"layout", "lattice"}}},
            {"load", {{"tau_over_sigma_n", 0.0}}}};
}

TEST(Lattice, HoldsWholeRowsOfEqualDiscs) {
    const Scene s = parse_scene(lattice_scene(300).dump());
    // 300 discs at l/h = 1: c = round(sqrt(300·√3/2)) = 16 columns, 19 rows.
    EXPECT_EQ(s.box_length(), 16.0);
    EXPECT_EQ(s.grains.interior, 16 * 19);
    EXPECT_EQ(s.grains.d_std, 0.0);
    EXPECT_EQ(s.grains.d_min, 1.0);
    EXPECT_EQ(s.grains.d_max, 1.0);
    // The layout is part of the resolved scene, so of the packing's hash.
    EXPECT_NE(scene_to_json(s).find("\"layout\":\"lattice\""), std::string::npos);
    nlohmann::json random = lattice_scene(304);
    random["grains"].erase("layout");
    random["grains"]["d_std"] = 0.0;
    random["grains"]["d_min"] = random["grains"]["d_max"] = 1.0;
    EXPECT_NE(preparation_hash(s), preparation_hash(parse_scene(random.dump())));
}

TEST(Lattice, RefusesADiameterLawByName) {
    nlohmann::json j = lattice_scene(300);
    j["grains"]["d_std"] = 0.2;
    try {
        parse_scene(j.dump());
        FAIL() << "a lattice with a diameter law was accepted";
    } catch (const SceneError& e) {
        EXPECT_EQ(e.key(), "grains.d_std");
    }
}

// Prepared under sigma_n the crystal stays one: its 2D porosity is the
// hexagonal packing's, 1 − π/(2√3) = 0.0931, less the elastic compression
// (overlaps of ~1e-3 d̄ under 1e-3 E), and no disc is without contacts.
TEST(Lattice, PreparesToACompressedCrystal) {
    World world = prepare_layer(parse_scene(lattice_scene(300).dump()));
    const Observables o = observe(world);
    test::report("lattice: |2D porosity − hexagonal| ", std::abs(o.porosity - 0.0931), 0.01);
    EXPECT_NEAR(o.porosity, 0.0931, 0.01);
    EXPECT_EQ(o.coordination, o.coordination_no_rattlers) << "no rattlers in a crystal";
    EXPECT_GT(o.coordination, 4.0);
}

}  // namespace
}  // namespace gouge
