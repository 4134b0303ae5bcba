#include "io/run_file.h"

#include <hdf5.h>

#include <fcntl.h>
#include <linux/falloc.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <stdexcept>
#include <utility>

#include "io/dataset_units.h"
#include "io/hdf5_handle.h"
#include "io/xdmf.h"

namespace gouge {

namespace {
using hdf5::check;
using hdf5::fail;
using hdf5::Handle;
using hdf5::string_type;

constexpr hsize_t kChunk = 1024;  // rows per chunk: small enough for prompt flushes

void write_attribute(hid_t obj, const char* name, double value) {
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle attr(check(H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT),
                      std::string("attribute ") + name),
                H5Aclose);
    H5Awrite(attr, H5T_NATIVE_DOUBLE, &value);
}

void write_attribute(hid_t obj, const char* name, long value) {
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle attr(check(H5Acreate2(obj, name, H5T_NATIVE_LONG, space, H5P_DEFAULT, H5P_DEFAULT),
                      std::string("attribute ") + name),
                H5Aclose);
    H5Awrite(attr, H5T_NATIVE_LONG, &value);
}

void write_attribute(hid_t obj, const char* name, const std::string& value) {
    Handle type(string_type(), H5Tclose);
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle attr(check(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT),
                      std::string("attribute ") + name),
                H5Aclose);
    const char* text = value.c_str();
    H5Awrite(attr, type, &text);
}

hid_t make_group(hid_t parent, const std::string& name) {
    return check(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                 "cannot create group " + name);
}

void rewrite_attribute(hid_t obj, const char* name, long value) {
    Handle attr(check(H5Aopen(obj, name, H5P_DEFAULT), std::string("attribute ") + name),
                H5Aclose);
    if (H5Awrite(attr, H5T_NATIVE_LONG, &value) < 0) fail(std::string("cannot write ") + name);
}

// A dataset of rows that grows along its first dimension; `width` 0 means 1D.
class Extendable {
  public:
    Extendable(hid_t parent, const std::string& name, hid_t file_type, hid_t memory_type,
               hsize_t width = 0)
        : memory_type_(memory_type), width_(width) {
        const int rank = width ? 2 : 1;
        hsize_t dims[2] = {0, width}, max_dims[2] = {H5S_UNLIMITED, width};
        hsize_t chunk[2] = {width ? std::max<hsize_t>(1, kChunk / width) : kChunk, width};
        Handle space(H5Screate_simple(rank, dims, max_dims), H5Sclose);
        Handle props(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
        H5Pset_chunk(props, rank, chunk);
        id_ = check(
            H5Dcreate2(parent, name.c_str(), file_type, space, H5P_DEFAULT, props, H5P_DEFAULT),
            "cannot create dataset " + name);
    }
    ~Extendable() {
        if (id_ >= 0) H5Dclose(id_);
    }
    Extendable(const Extendable&) = delete;
    Extendable& operator=(const Extendable&) = delete;

    // Appends `rows` rows read from `data` (rows × width values, row-major).
    void append(const void* data, hsize_t rows) {
        if (rows == 0) return;
        const int rank = width_ ? 2 : 1;
        hsize_t new_dims[2] = {size_ + rows, width_};
        if (H5Dset_extent(id_, new_dims) < 0) fail("cannot extend a dataset");
        Handle file_space(H5Dget_space(id_), H5Sclose);
        hsize_t start[2] = {size_, 0}, count[2] = {rows, width_};
        H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, count, nullptr);
        Handle memory_space(H5Screate_simple(rank, count, nullptr), H5Sclose);
        if (H5Dwrite(id_, memory_type_, memory_space, file_space, H5P_DEFAULT, data) < 0)
            fail("cannot write a dataset");
        size_ += rows;
    }
    hsize_t width() const { return width_; }
    hsize_t size() const { return size_; }

  private:
    hid_t id_ = -1;
    hid_t memory_type_;
    hsize_t width_;
    hsize_t size_ = 0;
};

void write_array(hid_t group, const std::string& name, hid_t type, const void* data, hsize_t n) {
    Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose);
    Handle set(
        check(H5Dcreate2(group, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
              "cannot create dataset " + name),
        H5Dclose);
    if (n) H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
}

void write_matrix(hid_t group, const std::string& name, hid_t type, const void* data, hsize_t rows,
                  hsize_t columns) {
    const hsize_t dims[2] = {rows, columns};
    Handle space(H5Screate_simple(2, dims, nullptr), H5Sclose);
    Handle set(
        check(H5Dcreate2(group, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
              "cannot create dataset " + name),
        H5Dclose);
    if (rows && columns) H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
}

// The series columns, in the order of the Observables they come from.
struct SeriesColumn {
    const char* name;
    double Observables::*member;
};
constexpr SeriesColumn kSeries[] = {
    {"time", &Observables::time},
    {"tau", &Observables::tau},
    {"sigma_n", &Observables::sigma_n},
    {"p_inj", &Observables::p_inj},
    {"sigma_eff", &Observables::sigma_eff},
    {"mu", &Observables::mu},
    {"velocity", &Observables::velocity},
    {"velocity_z", &Observables::velocity_z},
    {"slip", &Observables::slip},
    {"dilation", &Observables::dilation},
    {"thickness", &Observables::thickness},
    {"shear_rate", &Observables::shear_rate},
    {"porosity", &Observables::porosity},
    {"coordination", &Observables::coordination},
    {"coordination_no_rattlers", &Observables::coordination_no_rattlers},
    {"rattler_fraction", &Observables::rattler_fraction},
    {"kinetic_energy", &Observables::kinetic_energy},
    {"wall_contact_fx", &Observables::wall_contact_fx},
    {"wall_contact_fz", &Observables::wall_contact_fz},
    {"mean_pressure", &Observables::mean_pressure},
    {"top_pressure", &Observables::top_pressure},
    {"bottom_flux", &Observables::bottom_flux},
    {"diffusivity", &Observables::diffusivity},
    {"diffusion_time", &Observables::diffusion_time},
    {"clamped_porosity_nodes", &Observables::clamped_porosity_nodes},
};
}  // namespace

struct RunFile::Impl {
    hid_t file = -1;
    Units units;
    std::vector<XdmfSnapshot> xdmf;  // every snapshot written so far
    hid_t string = -1;
    std::unique_ptr<Handle> series_group, profiles_group, snapshots_group, journal_group,
        events_group;
    std::unique_ptr<Extendable> series_step;
    std::vector<std::unique_ptr<Extendable>> series;
    struct Profiles {
        std::unique_ptr<Handle> group;
        std::unique_ptr<Extendable> step, time, z, velocity_x, shear_rate, porosity;
        std::unique_ptr<Extendable> pressure;  // wet scenes only
    };
    std::map<int, Profiles> profiles;  // by bin count
    std::unique_ptr<Extendable> journal_step, journal_time, journal_id, journal_command,
        journal_request, journal_client, journal_series_rows, journal_state_hash;
    std::unique_ptr<Handle> hashes_group;
    std::unique_ptr<Extendable> hash_step, hash_time, hash_value;
    std::unique_ptr<Extendable> event_step, event_time, event_kind, event_detail, event_value;

    // A group of columns appended together, with the row count its
    // hdf5::kCommittedRows attribute says is complete on disk.
    struct Counted {
        hid_t group;
        const Extendable* column;  // any of the group's columns: all grow alike
        long committed = 0;
    };
    Counted journal_count{};
    std::vector<Counted> counted;  // every other group

    static Counted count(hid_t group, const Extendable* column) {
        write_attribute(group, hdf5::kCommittedRows, 0L);
        return {group, column, 0};
    }
    // Raises the group's count to its columns' length; true if it moved.
    static bool commit(Counted& c) {
        const long rows = static_cast<long>(c.column->size());
        if (rows == c.committed) return false;
        rewrite_attribute(c.group, hdf5::kCommittedRows, rows);
        c.committed = rows;
        return true;
    }

    void close() {
        counted.clear();
        series.clear();
        series_step.reset();
        profiles.clear();
        journal_step.reset(), journal_time.reset(), journal_id.reset(), journal_command.reset(),
            journal_request.reset(), journal_client.reset(), journal_series_rows.reset(),
            journal_state_hash.reset();
        hash_step.reset(), hash_time.reset(), hash_value.reset(), hashes_group.reset();
        event_step.reset(), event_time.reset(), event_kind.reset(), event_detail.reset(),
            event_value.reset();
        series_group.reset(), profiles_group.reset(), snapshots_group.reset(),
            journal_group.reset(), events_group.reset();
        if (string >= 0) H5Tclose(string);
        if (file >= 0) H5Fclose(file);
        file = string = -1;
    }
};

RunFile::RunFile(const std::string& path, const RunFileHeader& header, Existing existing)
    : impl_(std::make_unique<Impl>()), path_(path) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by exceptions
    Impl& m = *impl_;
    // EXCL: a file that appeared since the caller kept the old one is not
    // truncated either.
    const unsigned mode = existing == Existing::overwrite ? H5F_ACC_TRUNC : H5F_ACC_EXCL;
    m.file = H5Fcreate(path.c_str(), mode, H5P_DEFAULT, H5P_DEFAULT);
    if (m.file < 0)
        fail("cannot create " + path +
             (existing == Existing::refuse ? " (an existing run file is never replaced unless "
                                             "asked: --overwrite-run-file)"
                                           : ""));
    m.string = string_type();
    write_attribute(m.file, "format", std::string("gouge-run"));
    write_attribute(m.file, "format_version", 1L);
    write_attribute(m.file, "gouge_version", header.gouge_version);
    write_attribute(m.file, "protocol_version", static_cast<long>(header.protocol_version));
    write_attribute(m.file, "hdf5_version", std::string(H5_VERS_INFO));
    write_attribute(m.file, "scene_name", header.scene_name);
    write_attribute(m.file, "scene_json", header.scene_json);
    write_attribute(m.file, "wet", static_cast<long>(header.wet));
    write_attribute(m.file, "dt", header.dt);
    write_attribute(m.file, "unit_length_m", header.units.length_m());
    write_attribute(m.file, "unit_mass_kg", header.units.mass_kg());
    write_attribute(m.file, "unit_stress_pa", header.units.stress_pa());
    write_attribute(m.file, "unit_time_s", header.units.time_s());
    write_attribute(m.file, "unit_velocity_m_s", header.units.velocity_m_s());
    write_attribute(m.file, "rho_s_kg_m3", header.units.rho_s_kg_m3);
    if (!header.kept_run_file.empty())
        write_attribute(m.file, "previous_run_file", header.kept_run_file);
    label_attributes(m.file, header.units);

    m.series_group = std::make_unique<Handle>(make_group(m.file, "series"), H5Gclose);
    m.series_step =
        std::make_unique<Extendable>(*m.series_group, "step", H5T_STD_I64LE, H5T_NATIVE_LONG);
    for (const SeriesColumn& c : kSeries)
        m.series.push_back(std::make_unique<Extendable>(*m.series_group, c.name, H5T_IEEE_F64LE,
                                                        H5T_NATIVE_DOUBLE));
    m.profiles_group = std::make_unique<Handle>(make_group(m.file, "profiles"), H5Gclose);
    m.snapshots_group = std::make_unique<Handle>(make_group(m.file, "snapshots"), H5Gclose);

    m.journal_group = std::make_unique<Handle>(make_group(m.file, "journal"), H5Gclose);
    hid_t j = *m.journal_group;
    m.journal_step = std::make_unique<Extendable>(j, "step", H5T_STD_I64LE, H5T_NATIVE_LONG);
    m.journal_time = std::make_unique<Extendable>(j, "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE);
    m.journal_id = std::make_unique<Extendable>(j, "request_id", H5T_STD_U64LE, H5T_NATIVE_UINT64);
    m.journal_command = std::make_unique<Extendable>(j, "command", m.string, m.string);
    m.journal_request = std::make_unique<Extendable>(j, "request", m.string, m.string);
    m.journal_client = std::make_unique<Extendable>(j, "client", m.string, m.string);
    m.journal_series_rows =
        std::make_unique<Extendable>(j, "series_rows", H5T_STD_I64LE, H5T_NATIVE_LONG);
    m.journal_state_hash =
        std::make_unique<Extendable>(j, "state_hash", H5T_STD_U64LE, H5T_NATIVE_UINT64);

    m.hashes_group = std::make_unique<Handle>(make_group(m.file, "hashes"), H5Gclose);
    hid_t h = *m.hashes_group;
    m.hash_step = std::make_unique<Extendable>(h, "step", H5T_STD_I64LE, H5T_NATIVE_LONG);
    m.hash_time = std::make_unique<Extendable>(h, "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE);
    m.hash_value = std::make_unique<Extendable>(h, "state_hash", H5T_STD_U64LE, H5T_NATIVE_UINT64);

    m.events_group = std::make_unique<Handle>(make_group(m.file, "events"), H5Gclose);
    hid_t e = *m.events_group;
    m.event_step = std::make_unique<Extendable>(e, "step", H5T_STD_I64LE, H5T_NATIVE_LONG);
    m.event_time = std::make_unique<Extendable>(e, "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE);
    m.event_kind = std::make_unique<Extendable>(e, "kind", m.string, m.string);
    m.event_detail = std::make_unique<Extendable>(e, "detail", m.string, m.string);
    m.event_value = std::make_unique<Extendable>(e, "value", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE);
    m.units = header.units;
    for (hid_t g : {hid_t(*m.series_group), j, e, h}) label_datasets(g, m.units);
    m.journal_count = Impl::count(j, m.journal_step.get());
    m.counted = {Impl::count(*m.series_group, m.series_step.get()),
                 Impl::count(h, m.hash_step.get()), Impl::count(e, m.event_step.get())};
    flush();
}

RunFile::~RunFile() {
    try {
        close();
    } catch (const std::exception&) {
        impl_->close();  // the last counts stand; nothing else to do here
    }
}

void RunFile::append_series(const std::vector<Observables>& rows) {
    if (rows.empty() || impl_->file < 0) return;
    std::vector<long> steps;
    std::vector<double> column(rows.size());
    for (const Observables& o : rows) steps.push_back(o.step);
    impl_->series_step->append(steps.data(), rows.size());
    for (std::size_t c = 0; c < std::size(kSeries); ++c) {
        for (std::size_t r = 0; r < rows.size(); ++r) column[r] = rows[r].*kSeries[c].member;
        impl_->series[c]->append(column.data(), rows.size());
    }
}

void RunFile::append_profiles(long step, double time, const DepthProfiles& p) {
    Impl& m = *impl_;
    if (m.file < 0 || p.z.empty()) return;
    const int bins = static_cast<int>(p.z.size());
    auto it = m.profiles.find(bins);
    if (it == m.profiles.end()) {
        Impl::Profiles n;
        n.group = std::make_unique<Handle>(
            make_group(*m.profiles_group, "bins_" + std::to_string(bins)), H5Gclose);
        const hsize_t w = static_cast<hsize_t>(bins);
        n.step = std::make_unique<Extendable>(*n.group, "step", H5T_STD_I64LE, H5T_NATIVE_LONG);
        n.time = std::make_unique<Extendable>(*n.group, "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE);
        n.z = std::make_unique<Extendable>(*n.group, "z", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, w);
        n.velocity_x = std::make_unique<Extendable>(*n.group, "velocity_x", H5T_IEEE_F64LE,
                                                    H5T_NATIVE_DOUBLE, w);
        n.shear_rate = std::make_unique<Extendable>(*n.group, "shear_rate", H5T_IEEE_F64LE,
                                                    H5T_NATIVE_DOUBLE, w);
        n.porosity = std::make_unique<Extendable>(*n.group, "porosity", H5T_IEEE_F64LE,
                                                  H5T_NATIVE_DOUBLE, w);
        if (p.pressure.size() == p.z.size())
            n.pressure = std::make_unique<Extendable>(*n.group, "pressure", H5T_IEEE_F64LE,
                                                      H5T_NATIVE_DOUBLE, w);
        label_datasets(*n.group, m.units);
        m.counted.push_back(Impl::count(*n.group, n.step.get()));
        it = m.profiles.emplace(bins, std::move(n)).first;
    }
    Impl::Profiles& g = it->second;
    g.step->append(&step, 1);
    g.time->append(&time, 1);
    g.z->append(p.z.data(), 1);
    g.velocity_x->append(p.velocity_x.data(), 1);
    g.shear_rate->append(p.shear_rate.data(), 1);
    g.porosity->append(p.porosity.data(), 1);
    if (g.pressure && p.pressure.size() == p.z.size()) g.pressure->append(p.pressure.data(), 1);
}

void RunFile::write_snapshot(const SnapshotColumns& s) {
    Impl& m = *impl_;
    if (m.file < 0) return;
    std::string name = "step_" + std::to_string(s.step);
    // A second snapshot at the same step gets a suffix rather than failing.
    for (int k = 1; H5Lexists(*m.snapshots_group, name.c_str(), H5P_DEFAULT) > 0; ++k)
        name = "step_" + std::to_string(s.step) + "_" + std::to_string(k);
    Handle group(make_group(*m.snapshots_group, name), H5Gclose);
    write_attribute(group, "step", s.step);
    write_attribute(group, "time", s.time);
    write_array(group, "id", H5T_NATIVE_INT32, s.id.data(), s.id.size());
    write_array(group, "kind", H5T_NATIVE_INT32, s.kind.data(), s.kind.size());
    for (const auto& [column, values] : s.columns)
        write_array(group, column, H5T_NATIVE_DOUBLE, values.data(), values.size());
    std::vector<std::int32_t> pairs;
    for (std::size_t k = 0; k < s.contact_i.size(); ++k)
        pairs.insert(pairs.end(), {s.contact_i[k], s.contact_j[k]});
    write_matrix(group, "contacts", H5T_NATIVE_INT32, pairs.data(), s.contact_i.size(), 2);
    write_array(group, "contact_normal_force", H5T_NATIVE_DOUBLE, s.contact_normal.data(),
                s.contact_normal.size());
    write_array(group, "contact_tangential_force", H5T_NATIVE_DOUBLE, s.contact_tangential.data(),
                s.contact_tangential.size());
    const bool grid = s.pressure_nx > 0 && s.pressure.size() == std::size_t(s.pressure_nx) * s.pressure_nz;
    if (grid) {
        write_matrix(group, "pressure", H5T_NATIVE_DOUBLE, s.pressure.data(), s.pressure_nz,
                     s.pressure_nx);
        write_attribute(group, "pressure_dx", s.pressure_dx);
        write_attribute(group, "pressure_dz", s.pressure_dz);
        write_attribute(group, "pressure_z0", s.pressure_z0);
    }
    label_datasets(group, m.units);
    label_attributes(group, m.units);
    m.xdmf.push_back({name, s.step, s.time, static_cast<long>(s.id.size()),
                      static_cast<long>(s.contact_i.size()), grid ? s.pressure_nx : 0,
                      grid ? s.pressure_nz : 0, s.pressure_dx, s.pressure_dz, s.pressure_z0});
    const auto slash = path_.find_last_of('/');
    write_xdmf(xdmf_path_for(path_), slash == std::string::npos ? path_ : path_.substr(slash + 1),
               m.xdmf, m.units);
}

void RunFile::append_journal(const std::vector<JournalRow>& rows) {
    Impl& m = *impl_;
    if (rows.empty() || m.file < 0) return;
    std::vector<long> steps;
    std::vector<double> times;
    std::vector<std::uint64_t> ids;
    std::vector<const char*> commands, requests, clients;
    std::vector<long> series_rows;
    std::vector<std::uint64_t> hashes;
    for (const JournalRow& r : rows) {
        clients.push_back(r.client.c_str());
        series_rows.push_back(r.series_rows);
        hashes.push_back(r.state_hash);
        steps.push_back(r.step);
        times.push_back(r.time);
        ids.push_back(r.request_id);
        commands.push_back(r.command.c_str());
        requests.push_back(r.request.c_str());
    }
    m.journal_step->append(steps.data(), rows.size());
    m.journal_time->append(times.data(), rows.size());
    m.journal_id->append(ids.data(), rows.size());
    m.journal_command->append(commands.data(), rows.size());
    m.journal_request->append(requests.data(), rows.size());
    m.journal_client->append(clients.data(), rows.size());
    m.journal_series_rows->append(series_rows.data(), rows.size());
    m.journal_state_hash->append(hashes.data(), rows.size());
}

void RunFile::append_hashes(const std::vector<HashRow>& rows) {
    Impl& m = *impl_;
    if (rows.empty() || m.file < 0) return;
    std::vector<long> steps;
    std::vector<double> times;
    std::vector<std::uint64_t> hashes;
    for (const HashRow& r : rows) {
        steps.push_back(r.step);
        times.push_back(r.time);
        hashes.push_back(r.state_hash);
    }
    m.hash_step->append(steps.data(), rows.size());
    m.hash_time->append(times.data(), rows.size());
    m.hash_value->append(hashes.data(), rows.size());
}

void RunFile::append_events(const std::vector<EventRow>& rows) {
    Impl& m = *impl_;
    if (rows.empty() || m.file < 0) return;
    std::vector<long> steps;
    std::vector<double> times, values;
    std::vector<const char*> kinds, details;
    for (const EventRow& r : rows) {
        steps.push_back(r.step);
        times.push_back(r.time);
        values.push_back(r.value);
        kinds.push_back(r.kind.c_str());
        details.push_back(r.detail.c_str());
    }
    m.event_step->append(steps.data(), rows.size());
    m.event_time->append(times.data(), rows.size());
    m.event_kind->append(kinds.data(), rows.size());
    m.event_detail->append(details.data(), rows.size());
    m.event_value->append(values.data(), rows.size());
}

namespace {
// The descriptor of a file opened with HDF5's default (sec2) driver.
int descriptor_of(hid_t file) {
    void* handle = nullptr;
    if (H5Fget_vfd_handle(file, H5P_DEFAULT, &handle) < 0 || !handle) return -1;
    return *static_cast<int*>(handle);
}
}  // namespace

// In phases, so that a SIGKILL at any moment leaves counts that name only
// finished rows: the rows first, then the journal's count, then the others'.
// The journal's count is on disk before any series row it explains is
// counted, so a replay never meets a kept row after a command it lacks.
void RunFile::flush() {
    Impl& m = *impl_;
    if (m.file < 0) return;
    const auto flush_file = [&] {
        if (H5Fflush(m.file, H5F_SCOPE_GLOBAL) < 0) fail("cannot flush " + path_);
    };
    flush_file();
    if (Impl::commit(m.journal_count)) flush_file();
    bool moved = false;
    for (Impl::Counted& c : m.counted) moved |= Impl::commit(c);
    if (moved) flush_file();
    struct stat st {};
    const int fd = descriptor_of(impl_->file);
    if (fd >= 0 && ::fstat(fd, &st) == 0) flushed_bytes_ = static_cast<std::uint64_t>(st.st_size);
}

void RunFile::close() {
    if (!impl_ || impl_->file < 0) return;
    flush();  // a reader trusts only the rows counted at a flush
    impl_->close();
}

RunFile::Reserve RunFile::reserve(std::uint64_t bytes) {
    if (impl_->file < 0) return Reserve::reserved;
    const int fd = descriptor_of(impl_->file);
    struct stat st {};
    if (fd < 0 || ::fstat(fd, &st) != 0) return Reserve::unsupported;
    if (::fallocate(fd, FALLOC_FL_KEEP_SIZE, st.st_size, static_cast<off_t>(bytes)) == 0)
        return Reserve::reserved;
    if (errno == ENOSPC || errno == EFBIG || errno == EDQUOT) return Reserve::no_space;
    return Reserve::unsupported;
}

void RunFile::abandon() {
    if (abandoned_ || !impl_ || impl_->file < 0) return;
    abandoned_ = true;
    const int fd = descriptor_of(impl_->file);
    const int null = ::open("/dev/null", O_RDWR | O_CLOEXEC);
    // HDF5's descriptor now writes nowhere (reads there come back empty, and
    // the sec2 driver zero-fills them); the real file is closed with it.
    if (fd >= 0 && null >= 0) (void)::dup2(null, fd);
    if (null >= 0) ::close(null);
    try {
        impl_->close();
    } catch (...) {
    }
}

std::vector<std::pair<std::string, double Observables::*>> series_columns() {
    std::vector<std::pair<std::string, double Observables::*>> out;
    for (const SeriesColumn& c : kSeries) out.emplace_back(c.name, c.member);
    return out;
}

}  // namespace gouge
