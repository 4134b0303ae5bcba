#include "io/state_file.h"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <stdexcept>
#include <vector>

#include <unistd.h>

namespace gouge {

namespace {
constexpr char kMagic[8] = {'G', 'O', 'U', 'G', 'E', 'S', 'T', '1'};

class RecordWriter {
public:
    explicit RecordWriter(std::ofstream& out) : out_(out) {}
    void bytes(const std::string& name, const void* data, std::uint32_t element, std::uint64_t count) {
        const auto n = static_cast<std::uint32_t>(name.size());
        out_.write(reinterpret_cast<const char*>(&n), sizeof n);
        out_.write(name.data(), n);
        out_.write(reinterpret_cast<const char*>(&element), sizeof element);
        out_.write(reinterpret_cast<const char*>(&count), sizeof count);
        out_.write(static_cast<const char*>(data), static_cast<std::streamsize>(element * count));
    }
    template <class T>
    void column(const std::string& name, const std::vector<T>& v) {
        bytes(name, v.data(), sizeof(T), v.size());
    }
    template <class T>
    void scalar(const std::string& name, const T& v) {
        bytes(name, &v, sizeof(T), 1);
    }
    template <class T>
    void optional_column(const std::string& name, const std::vector<T>& v) {
        column(name, v);
    }

private:
    std::ofstream& out_;
};

struct Record {
    std::uint32_t element = 0;
    std::vector<char> data;
};

class RecordReader {
public:
    RecordReader(std::map<std::string, Record> records, std::string path)
        : records_(std::move(records)), path_(std::move(path)) {}
    const Record& get(const std::string& name, std::uint32_t element) const {
        auto it = records_.find(name);
        if (it == records_.end()) fail("record '" + name + "' is missing");
        if (it->second.element != element) fail("record '" + name + "' has the wrong element size");
        return it->second;
    }
    template <class T>
    void column(const std::string& name, std::vector<T>& v) const {
        const Record& r = get(name, sizeof(T));
        v.resize(r.data.size() / sizeof(T));
        if (!v.empty()) std::memcpy(v.data(), r.data.data(), r.data.size());
    }
    template <class T>
    void scalar(const std::string& name, T& v) const {
        const Record& r = get(name, sizeof(T));
        if (r.data.size() != sizeof(T)) fail("record '" + name + "' is not a scalar");
        std::memcpy(&v, r.data.data(), sizeof(T));
    }
    // A record files written by earlier versions lack: absent reads as empty.
    template <class T>
    void optional_column(const std::string& name, std::vector<T>& v) const {
        if (has(name)) column(name, v);
        else v.clear();
    }
    bool has(const std::string& name) const { return records_.count(name) != 0; }
    [[noreturn]] void fail(const std::string& what) const {
        throw std::runtime_error("state file " + path_ + ": " + what);
    }

private:
    std::map<std::string, Record> records_;
    std::string path_;
};

template <class Io, class Wall>
void wall_scalars(Io& io, Wall& w) {
    io.scalar("wall.x", w.x); io.scalar("wall.z", w.z);
    io.scalar("wall.vx", w.vx); io.scalar("wall.vz", w.vz);
    io.scalar("wall.mass", w.mass); io.scalar("wall.fx", w.fx); io.scalar("wall.fz", w.fz);
    io.scalar("wall.contact_fx", w.contact_fx); io.scalar("wall.contact_fz", w.contact_fz);
    io.scalar("wall.fluid_fz", w.fluid_fz); io.scalar("wall.held", w.held);
}

template <class Io, class State>
void state_records(Io& io, State& s) {
    s.grains.for_each_field([&](const char* name, auto& c) { io.column(std::string("grains.") + name, c); });
    s.neighbours.for_each_field([&](const char* name, auto& c) { io.column(std::string("neighbours.") + name, c); });
    s.wall.for_each_field([&](const char* name, auto& c) { io.column(std::string("wall.") + name, c); });
    wall_scalars(io, s.wall);
    io.scalar("grains.n_interior", s.grains.n_interior);
    io.scalar("grains.n_bottom", s.grains.n_bottom);
    io.scalar("grains.n_top", s.grains.n_top);
    io.scalar("neighbours.builds", s.neighbours.builds);
    io.scalar("loads.sigma_n", s.loads.sigma_n);
    io.scalar("loads.tau", s.loads.tau);
    io.scalar("loads.p_inj", s.loads.p_inj);
    io.scalar("step", s.step);
    io.scalar("time", s.time);
    io.scalar("reference_x", s.reference_x);
    io.scalar("reference_z", s.reference_z);
}

// Fluid records exist only for a wet world (a dry state has none to read).
template <class Io, class State>
void fluid_records(Io& io, State& s) {
    s.fluid.for_each_field([&](const char* name, auto& c) {
        const std::string record = std::string("fluid.") + name;
        if (FluidState::optional_field(name)) io.optional_column(record, c);
        else io.column(record, c);
    });
    io.scalar("fluid.nx", s.fluid.nx);
    io.scalar("fluid.nz", s.fluid.nz);
    io.scalar("fluid.height", s.fluid.height);
}
}  // namespace

void save_state(const std::string& path, const World& world,
                const std::map<std::string, std::string>& extra) {
    // A name of this process's own: two servers preparing the same packing
    // into one cache must not write into each other's temporary file.
    const std::string temporary = path + ".tmp." + std::to_string(::getpid());
    // A stale temporary (or a symlink planted under its name) is removed, not
    // followed: unlink acts on the link itself, so the write stays where the
    // caller resolved `path` to be.
    std::remove(temporary.c_str());
    {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        if (!out) throw std::runtime_error("cannot write state file " + temporary);
        out.write(kMagic, sizeof kMagic);
        RecordWriter writer(out);
        const std::string scene = scene_to_json(world.scene());
        writer.bytes("scene", scene.data(), 1, scene.size());
        WorldState state = world.export_state();
        state_records(writer, state);
        if (!state.fluid.empty()) fluid_records(writer, state);
        for (const auto& [name, bytes] : extra) writer.bytes("extra." + name, bytes.data(), 1, bytes.size());
        out.flush();
        if (!out) throw std::runtime_error("error while writing state file " + temporary);
    }
    if (std::rename(temporary.c_str(), path.c_str()) != 0)
        throw std::runtime_error("cannot rename " + temporary + " to " + path);
}

LoadedState load_state(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("state file " + path + ": cannot be opened");
    char magic[sizeof kMagic];
    if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof kMagic) != 0)
        throw std::runtime_error("state file " + path + ": not a Gouge state file (bad magic)");
    std::map<std::string, Record> records;
    for (;;) {
        std::uint32_t name_length = 0;
        if (!in.read(reinterpret_cast<char*>(&name_length), sizeof name_length)) break;
        if (name_length > 256) throw std::runtime_error("state file " + path + ": corrupt record header");
        std::string name(name_length, '\0');
        Record r;
        std::uint64_t count = 0;
        if (!in.read(name.data(), name_length) || !in.read(reinterpret_cast<char*>(&r.element), sizeof r.element) ||
            !in.read(reinterpret_cast<char*>(&count), sizeof count) || r.element == 0 || r.element > 64 ||
            count > (1ULL << 34))
            throw std::runtime_error("state file " + path + ": truncated or corrupt record '" + name + "'");
        r.data.resize(r.element * count);
        if (!in.read(r.data.data(), static_cast<std::streamsize>(r.data.size())))
            throw std::runtime_error("state file " + path + ": truncated record '" + name + "'");
        records.emplace(std::move(name), std::move(r));
    }
    std::map<std::string, std::string> extra;
    for (const auto& [name, r] : records)
        if (name.rfind("extra.", 0) == 0 && r.element == 1)
            extra.emplace(name.substr(6), std::string(r.data.begin(), r.data.end()));
    RecordReader reader(std::move(records), path);
    const Record& scene_record = reader.get("scene", 1);
    LoadedState loaded{parse_recorded_scene(std::string(scene_record.data.begin(), scene_record.data.end())), {}, {}};
    state_records(reader, loaded.state);
    if (reader.has("fluid.pressure")) fluid_records(reader, loaded.state);
    loaded.extra = std::move(extra);
    const std::size_t n = loaded.state.grains.x.size();
    if (loaded.state.grains.id.size() != n || loaded.state.neighbours.row_start.size() != n + 1)
        reader.fail("inconsistent array sizes");
    return loaded;
}

}  // namespace gouge
