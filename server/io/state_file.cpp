#include "io/state_file.h"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <stdexcept>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>

#include "io/atomic_file.h"
#include "io/state_check.h"
#include "io/state_records.h"

namespace gouge {

namespace {
// Collects the records of a state, in the order they are written.
class RecordWriter {
public:
    void bytes(const std::string& name, const void* data, std::uint32_t element, std::uint64_t count) {
        records_.push_back({name, element,
                            std::string(static_cast<const char*>(data), element * count)});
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
    std::vector<StateRecord>& records() { return records_; }

private:
    std::vector<StateRecord> records_;
};

// Hands out the records by name and type. Lengths are only taken here; what
// they must be is io/state_check.h's business.
class RecordReader {
public:
    RecordReader(std::vector<StateRecord> records, std::string path) : path_(std::move(path)) {
        for (StateRecord& r : records) records_.emplace(r.name, std::move(r));
    }
    const StateRecord& get(const std::string& name, std::uint32_t element) const {
        auto it = records_.find(name);
        if (it == records_.end()) fail("record '" + name + "' is missing");
        if (it->second.element != element)
            fail("record '" + name + "' has elements of " + std::to_string(it->second.element) +
                 " bytes; " + std::to_string(element) + " expected");
        return it->second;
    }
    template <class T>
    void column(const std::string& name, std::vector<T>& v) const {
        const StateRecord& r = get(name, sizeof(T));
        v.resize(r.bytes.size() / sizeof(T));
        if (!v.empty()) std::memcpy(v.data(), r.bytes.data(), r.bytes.size());
    }
    // Grain kinds: only the enum's values may become GrainKind.
    void column(const std::string& name, std::vector<GrainKind>& v) const {
        const StateRecord& r = get(name, 1);
        v.resize(r.bytes.size());
        for (std::size_t k = 0; k < v.size(); ++k) {
            const auto b = static_cast<unsigned char>(r.bytes[k]);
            if (b > 2)
                fail("record '" + name + "'[" + std::to_string(k) + "] = " + std::to_string(b) +
                     ": 0 (interior), 1 (bottom wall) or 2 (top wall)");
            v[k] = static_cast<GrainKind>(b);
        }
    }
    template <class T>
    void scalar(const std::string& name, T& v) const {
        const StateRecord& r = get(name, sizeof(T));
        if (r.bytes.size() != sizeof(T)) fail("record '" + name + "' is not a scalar");
        std::memcpy(&v, r.bytes.data(), sizeof(T));
    }
    // A bool may only be read from 0 or 1.
    void scalar(const std::string& name, bool& v) const {
        std::uint8_t b = 0;
        scalar(name, b);
        if (b > 1) fail("record '" + name + "' = " + std::to_string(b) + ": 0 or 1");
        v = b == 1;
    }
    // A record files written by earlier versions lack: absent reads as empty.
    template <class T>
    void optional_column(const std::string& name, std::vector<T>& v) const {
        if (has(name)) column(name, v);
        else v.clear();
    }
    bool has(const std::string& name) const { return records_.count(name) != 0; }
    const std::map<std::string, StateRecord>& all() const { return records_; }
    [[noreturn]] void fail(const std::string& what) const {
        throw std::runtime_error("state file " + path_ + ": " + what);
    }

private:
    std::map<std::string, StateRecord> records_;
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

std::string encode_state(const World& world, const std::map<std::string, std::string>& extra) {
    RecordWriter writer;
    const std::string scene = scene_to_json(world.scene());
    writer.bytes("scene", scene.data(), 1, scene.size());
    WorldState state = world.export_state();
    state_records(writer, state);
    if (!state.fluid.empty()) fluid_records(writer, state);
    for (const auto& [name, bytes] : extra) writer.bytes("extra." + name, bytes.data(), 1, bytes.size());
    return encode_state_records(writer.records());
}

void save_state(const std::string& path, const World& world,
                const std::map<std::string, std::string>& extra) {
    // Through a random temporary beside it (two servers preparing the same
    // packing into one cache never share one), renamed over the name.
    try {
        write_file_atomically(path, encode_state(world, extra));
    } catch (const std::exception& e) {
        throw std::runtime_error(std::string("state file: ") + e.what());
    }
}

LoadedState decode_state(const std::string& bytes, const std::string& shown) {
    RecordReader reader(decode_state_records(bytes, shown), shown);
    std::map<std::string, std::string> extra;
    for (const auto& [name, r] : reader.all())
        if (name.rfind("extra.", 0) == 0 && r.element == 1) extra.emplace(name.substr(6), r.bytes);
    const StateRecord& scene_record = reader.get("scene", 1);
    LoadedState loaded;
    try {
        loaded.scene = parse_recorded_scene(scene_record.bytes);
    } catch (const std::exception& e) {  // SceneError, or JSON that does not parse
        reader.fail(std::string("record 'scene': ") + e.what());
    }
    state_records(reader, loaded.state);
    if (reader.has("fluid.pressure")) fluid_records(reader, loaded.state);
    loaded.extra = std::move(extra);
    check_state(loaded.scene, loaded.state, shown);
    return loaded;
}

LoadedState load_state(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw std::runtime_error("state file " + path + ": cannot be opened (" +
                                         std::strerror(errno) + ")");
    try {
        LoadedState loaded = load_state(fd, path);
        ::close(fd);
        return loaded;
    } catch (...) {
        ::close(fd);
        throw;
    }
}

LoadedState load_state(int fd, const std::string& shown) {
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode))
        throw std::runtime_error("state file " + shown + ": not a regular file");
    if (st.st_size > kMaxStateFileBytes)
        throw std::runtime_error("state file " + shown + ": " + std::to_string(st.st_size) +
                                 " bytes; at most " + std::to_string(kMaxStateFileBytes) + " allowed");
    std::string bytes(static_cast<std::size_t>(st.st_size), '\0');
    std::size_t got = 0;
    while (got < bytes.size()) {
        const ssize_t n = ::pread(fd, bytes.data() + got, bytes.size() - got, static_cast<off_t>(got));
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) throw std::runtime_error("state file " + shown + ": read error (" +
                                            std::strerror(errno) + ")");
        if (n == 0) break;  // shrank while being read: decoding finds it short
        got += static_cast<std::size_t>(n);
    }
    bytes.resize(got);
    return decode_state(bytes, shown);
}

}  // namespace gouge
