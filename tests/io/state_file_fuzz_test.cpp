// A damaged or crafted state file is refused with an error naming what is
// wrong, and never reaches a World: every single-bit flip (the checksum),
// every truncation, and crafted records carrying a valid checksum (an index
// out of range, a short column, a NaN radius, counts beyond the file, ...).
// The ASan build runs this test: a refusal that read out of bounds first
// fails it too. What must not change: the untouched bytes still decode to a
// World that continues bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <random>

#include "core/preparation/packing.h"
#include "io/state_file.h"
#include "io/state_records.h"

namespace gouge {
namespace {

const Scene& dry_scene() {
    static const Scene s = parse_scene(
        R"({"name": "fuzz-dry", "grains": {"interior": 120, "aspect": 2.0, "seed": 4},
            "integration": {"c_dt": 0.2}})");
    return s;
}

const Scene& wet_scene() {
    static const Scene s = parse_scene(
        R"({"name": "fuzz-wet", "grains": {"interior": 120, "aspect": 2.0, "seed": 4},
            "integration": {"c_dt": 0.2}, "fluid": {"k_c": 1e-8, "n_f": 3}})");
    return s;
}

// Stepped a little, so that springs, forces and the fluid are all non-trivial.
const std::string& good_bytes(bool wet) {
    static const std::string dry_bytes = [] {
        World w = prepare_layer(dry_scene());
        w.run(50);
        return encode_state(w, {{"service.note", "kept"}});
    }();
    static const std::string wet_bytes = [] {
        World w = prepare_layer(wet_scene());
        w.run(50);
        return encode_state(w);
    }();
    return wet ? wet_bytes : dry_bytes;
}

// The refusal's message, or "" if the bytes were accepted.
std::string refusal(const std::string& bytes) {
    try {
        LoadedState loaded = decode_state(bytes, "fuzz.state");
        World w(loaded.scene, std::move(loaded.state));  // must not be reached for bad input
        return "";
    } catch (const std::runtime_error& e) {
        return e.what();
    }
}

TEST(StateFileFuzz, TheGoodFileStillContinuesBitForBit) {
    for (bool wet : {false, true}) {
        LoadedState loaded = decode_state(good_bytes(wet), "good.state");
        World restored(loaded.scene, std::move(loaded.state));
        EXPECT_EQ(encode_state(restored, wet ? std::map<std::string, std::string>{}
                                             : std::map<std::string, std::string>{
                                                   {"service.note", "kept"}}),
                  good_bytes(wet));
        EXPECT_EQ(loaded.extra.count("service.note"), wet ? 0u : 1u);
    }
}

TEST(StateFileFuzz, EveryBitFlipIsRefused) {
    std::mt19937_64 rng(12345);
    for (bool wet : {false, true}) {
        const std::string& good = good_bytes(wet);
        std::uniform_int_distribution<std::size_t> at(0, good.size() * 8 - 1);
        for (int k = 0; k < 600; ++k) {
            std::string bad = good;
            const std::size_t bit = k < 64 ? static_cast<std::size_t>(k) : at(rng);  // the magic, then anywhere
            bad[bit / 8] = static_cast<char>(bad[bit / 8] ^ (1 << (bit % 8)));
            const std::string why = refusal(bad);
            ASSERT_NE(why, "") << "bit " << bit << " flipped was accepted";
            EXPECT_EQ(why.rfind("state file fuzz.state: ", 0), 0u) << why;
        }
    }
}

TEST(StateFileFuzz, EveryTruncationIsRefused) {
    for (bool wet : {false, true}) {
        const std::string& good = good_bytes(wet);
        const std::size_t stride = std::max<std::size_t>(1, good.size() / 400);
        for (std::size_t n = 0; n < good.size(); n += (n < 256 || n + 64 > good.size()) ? 1 : stride) {
            const std::string why = refusal(good.substr(0, n));
            ASSERT_NE(why, "") << "a file cut at " << n << " of " << good.size() << " was accepted";
        }
    }
}

// Records of the good file, changed by `edit`, sealed with a valid checksum.
std::string crafted(bool wet, const std::function<void(std::vector<StateRecord>&)>& edit) {
    std::vector<StateRecord> records = decode_state_records(good_bytes(wet), "good.state");
    edit(records);
    return encode_state_records(records);
}

StateRecord& record(std::vector<StateRecord>& records, const std::string& name) {
    for (StateRecord& r : records)
        if (r.name == name) return r;
    throw std::logic_error("no record " + name);
}

template <class T>
void set(std::vector<StateRecord>& records, const std::string& name, std::size_t k, T value) {
    StateRecord& r = record(records, name);
    ASSERT_EQ(r.element, sizeof(T));
    ASSERT_LT(k * sizeof(T), r.bytes.size());
    std::memcpy(r.bytes.data() + k * sizeof(T), &value, sizeof(T));
}

struct Craft {
    const char* what;
    bool wet;
    std::function<void(std::vector<StateRecord>&)> edit;
    const char* named;  // the error must contain this
};

TEST(StateFileFuzz, CraftedFieldsAreRefusedByName) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    const std::vector<Craft> crafts = {
        {"a neighbour index of 1e6", false,
         [](auto& r) { set<std::int32_t>(r, "neighbours.partner", 3, 1000000); },
         "'neighbours.partner'[3] = 1000000"},
        {"a negative neighbour index", false,
         [](auto& r) { set<std::int32_t>(r, "neighbours.partner", 0, -1); }, "neighbours.partner"},
        {"a short column", false, [](auto& r) { record(r, "grains.radius").bytes.resize(8 * 10); },
         "'grains.radius' has 10 elements"},
        {"a long column", false, [](auto& r) { record(r, "grains.vx").bytes.append(8, '\0'); },
         "'grains.vx' has"},
        {"a NaN radius", false, [&](auto& r) { set<double>(r, "grains.radius", 5, nan); },
         "'grains.radius'[5] = nan"},
        {"a negative radius", false, [](auto& r) { set<double>(r, "grains.radius", 5, -0.5); },
         "a positive finite radius"},
        {"a zero mass", false, [](auto& r) { set<double>(r, "grains.mass", 0, 0.0); }, "grains.mass"},
        {"an infinite velocity", false, [&](auto& r) { set<double>(r, "grains.vz", 7, inf); },
         "'grains.vz'[7] = inf"},
        {"a repeated id", false, [](auto& r) { set<std::int32_t>(r, "grains.id", 1, 0); },
         "'grains.id'[1] = 0"},
        {"an id out of range", false, [](auto& r) { set<std::int32_t>(r, "grains.id", 2, 1 << 30); },
         "grains.id"},
        {"a kind out of the enum", false, [](auto& r) { set<std::uint8_t>(r, "grains.kind", 0, 9); },
         "'grains.kind'[0] = 9"},
        {"a wall grain among the interior", false,
         [](auto& r) { set<std::uint8_t>(r, "grains.kind", 0, 2); }, "'grains.kind'[0] = 2"},
        {"an interior count of 1e6", false,
         [](auto& r) { set<int>(r, "grains.n_interior", 0, 1000000); }, "grains.n_interior"},
        {"a negative top row", false, [](auto& r) { set<int>(r, "grains.n_top", 0, -5); },
         "grains.n_top"},
        {"a row_start that goes back", false,
         [](auto& r) { set<std::int32_t>(r, "neighbours.row_start", 10, 0); }, "neighbours.row_start"},
        {"a row_start beyond the pairs", false,
         [](auto& r) {
             StateRecord& rs = record(r, "neighbours.row_start");
             const std::size_t last = rs.bytes.size() / 4 - 1;
             set<std::int32_t>(r, "neighbours.row_start", last, 1 << 29);
         },
         "neighbours.row_start"},
        {"springs not one per pair", false, [](auto& r) { record(r, "neighbours.shear").bytes.resize(8); },
         "neighbours.shear"},
        {"a wall of no mass", false, [](auto& r) { set<double>(r, "wall.mass", 0, 0.0); }, "wall.mass"},
        {"a held flag of 7", false, [](auto& r) { set<std::uint8_t>(r, "wall.held", 0, 7); },
         "'wall.held' = 7"},
        {"a wall offset list too short", false,
         [](auto& r) { record(r, "wall.grain_dx").bytes.clear(); }, "wall.grain_dx"},
        {"a grain a light year away", false, [](auto& r) { set<double>(r, "grains.z", 0, 1e15); },
         "'grains.z' span"},
        {"a grain beyond the cell arithmetic", false,
         [](auto& r) { set<double>(r, "grains.x", 0, 1e300); }, "grains.x"},
        {"an infinite time", false, [&](auto& r) { set<double>(r, "time", 0, inf); }, "'time' = inf"},
        {"a negative step", false, [](auto& r) { set<long>(r, "step", 0, -3); }, "'step' = -3"},
        {"a NaN load", false, [&](auto& r) { set<double>(r, "loads.sigma_n", 0, nan); },
         "loads.sigma_n"},
        {"a scene that is not JSON", false, [](auto& r) { record(r, "scene").bytes = "{not json"; },
         "record 'scene'"},
        {"a scene that fails the scene checks", false,
         [](auto& r) {
             std::string& s = record(r, "scene").bytes;
             const auto at = s.find("\"mu_g\":");
             s.replace(at, std::string("\"mu_g\":").size(), "\"mu_g\":-");
         },
         "record 'scene'"},
        {"a scene of other grains", false,
         [](auto& r) {
             std::string& s = record(r, "scene").bytes;
             const auto at = s.find("\"interior\":");
             s.replace(at, std::string("\"interior\":").size(), "\"interior\":1");
         },
         "grains.n_interior"},
        {"an element size of 3", false, [](auto& r) { record(r, "grains.x").element = 3; },
         ""},  // encode refuses the bytes or decode the size: either way not accepted
        {"a record missing", false,
         [](auto& r) {
             r.erase(std::find_if(r.begin(), r.end(), [](auto& x) { return x.name == "grains.mass"; }));
         },
         "'grains.mass' is missing"},
        {"a record twice", false, [](auto& r) { r.push_back(record(r, "step")); }, "'step' appears twice"},
        {"a wrong element size", false, [](auto& r) { record(r, "grains.n_top").element = 1; },
         "'grains.n_top' has elements of 1 bytes"},
        {"fluid records in a dry scene", false,
         [](auto& r) {
             for (StateRecord x : decode_state_records(good_bytes(true), "wet"))
                 if (x.name.rfind("fluid.", 0) == 0) r.push_back(x);
         },
         "fluid records in a state of the dry scene"},
        {"a fluid grid of the wrong width", true, [](auto& r) { set<int>(r, "fluid.nx", 0, 3); },
         "fluid.nx"},
        {"a fluid grid of 2^31 nodes", true,
         [](auto& r) {
             set<int>(r, "fluid.nx", 0, 65536);
             set<int>(r, "fluid.nz", 0, 32768);
         },
         "fluid.n"},
        {"a short pressure column", true, [](auto& r) { record(r, "fluid.pressure").bytes.resize(16); },
         "fluid.pressure"},
        {"a NaN pressure", true, [&](auto& r) { set<double>(r, "fluid.pressure", 4, nan); },
         "'fluid.pressure'[4] = nan"},
        {"held forces not one per grain", true,
         [](auto& r) { record(r, "fluid.grain_fx").bytes.resize(8 * 3); }, "fluid.grain_fx"},
    };
    int unwritable = 0;
    for (const Craft& c : crafts) {
        std::string bytes;
        try {
            bytes = crafted(c.wet, c.edit);
        } catch (const std::logic_error& e) {
            // Only the element size of 3 cannot even be written.
            EXPECT_NE(std::string(e.what()).find("whole number of elements"), std::string::npos)
                << c.what << ": " << e.what();
            ++unwritable;
            continue;
        }
        const std::string why = refusal(bytes);
        ASSERT_NE(why, "") << c.what << ": accepted";
        EXPECT_NE(why.find(c.named), std::string::npos) << c.what << ": " << why;
        if (std::getenv("GOUGE_PRINT_REFUSALS")) std::printf("%s: %s\n", c.what, why.c_str());
    }
    EXPECT_LE(unwritable, 1);
}

// Raw framing with a valid checksum after it cannot matter: counts are
// checked against the bytes left before anything is allocated.
TEST(StateFileFuzz, CountsBeyondTheFileAreRefusedBeforeAllocating) {
    std::string bad = good_bytes(false);
    // The first record's count (after magic, name length, "scene", element).
    const std::size_t count_at = 8 + 4 + 5 + 4;
    for (std::uint64_t count : {std::uint64_t(1) << 31, std::uint64_t(1) << 40, ~std::uint64_t(0)}) {
        std::memcpy(bad.data() + count_at, &count, sizeof count);
        const std::string why = refusal(bad);
        EXPECT_NE(why.find("claims"), std::string::npos) << why;
    }
    EXPECT_NE(refusal(good_bytes(false) + "x").find("after the checksum"), std::string::npos);
    EXPECT_NE(refusal("GOUGEST2").find("no checksum record"), std::string::npos);
    EXPECT_NE(refusal("NOTGOUGE").find("not a Gouge state file"), std::string::npos);
}

}  // namespace
}  // namespace gouge
