#include "io/dataset_units.h"

#include <hdf5.h>

#include <cmath>
#include <map>
#include <vector>

namespace gouge {

namespace {
// Dataset name -> nondimensional unit. Names are shared across groups
// (series, profiles, snapshots, journal, events) and mean the same everywhere.
const std::map<std::string, std::string>& unit_of_name() {
    static const std::map<std::string, std::string> table = {
        {"step", "steps"},         {"time", "t0"},          {"tau", "E"},
        {"sigma_n", "E"},          {"p_inj", "E"},          {"sigma_eff", "E"},
        {"mu", "1"},               {"velocity", "d̄/t0"},    {"velocity_z", "d̄/t0"},
        {"slip", "d̄"},             {"dilation", "d̄"},       {"thickness", "d̄"},
        {"shear_rate", "1/t0"},    {"porosity", "1"},       {"coordination", "1"},
        {"coordination_no_rattlers", "1"}, {"rattler_fraction", "1"},
        {"kinetic_energy", "E·d̄³"}, {"wall_contact_fx", "E·d̄²"}, {"wall_contact_fz", "E·d̄²"},
        {"mean_pressure", "E"},    {"top_pressure", "E"},   {"bottom_flux", "d̄/t0"},
        {"diffusivity", "d̄²/t0"},  {"diffusion_time", "t0"},   {"clamped_porosity_nodes", "1"},
        // profiles
        {"z", "d̄"},                {"velocity_x", "d̄/t0"},  {"pressure", "E"},
        // snapshots
        {"id", "1"},               {"kind", "1"},           {"x", "d̄"},
        {"vx", "d̄/t0"},            {"vz", "d̄/t0"},          {"radius", "d̄"},
        {"theta", "rad"},          {"omega", "rad/t0"},     {"contacts", "1"},
        {"contact_normal_force", "E·d̄²"}, {"contact_tangential_force", "E·d̄²"},
        // journal and events
        {"request_id", "1"},       {"command", "text"},     {"request", "text"},
        {"detail", "text"},        {"value", "by kind"},
        {"series_rows", "1"},      {"state_hash", "1"},
    };
    return table;
}
}  // namespace

namespace {
// A nondimensional unit with its SI counterpart and size.
DatasetUnit with_si(const std::string& nd, const Units& u) {
    if (nd == "t0") return {nd, "s", u.time_s()};
    if (nd == "E") return {nd, "Pa", u.stress_pa()};
    if (nd == "d̄") return {nd, "m", u.length_m()};
    if (nd == "d̄/t0") return {nd, "m/s", u.velocity_m_s()};
    if (nd == "1/t0") return {nd, "1/s", 1.0 / u.time_s()};
    if (nd == "rad/t0") return {nd, "rad/s", 1.0 / u.time_s()};
    if (nd == "E·d̄²") return {nd, "N", u.force_n()};
    if (nd == "E·d̄³") return {nd, "J", u.energy_j()};
    if (nd == "d̄²/t0") return {nd, "m²/s", u.length_m() * u.length_m() / u.time_s()};
    if (nd == "by kind")
        return {"by kind: slip_event d̄, failure/arrest d̄/t0, load_changed t0",
                "by kind: m, m/s, s", std::nan("")};
    return {nd, nd, 1.0};  // 1, rad, steps, text
}
}  // namespace

DatasetUnit dataset_unit(const std::string& name, const Units& u) {
    const auto it = unit_of_name().find(name);
    // events/kind is text, snapshots/kind a number: the event columns say so.
    return with_si(it == unit_of_name().end() ? "1" : it->second, u);
}

namespace {
// Variable-length UTF-8, as the run file's other text attributes (read back as str).
void put(hid_t object, const char* name, const std::string& text) {
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t attr = H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    const char* data = text.c_str();
    H5Awrite(attr, type, &data);
    H5Aclose(attr);
    H5Sclose(space);
    H5Tclose(type);
}

void put(hid_t object, const char* name, double value) {
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t attr = H5Acreate2(object, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(attr, H5T_NATIVE_DOUBLE, &value);
    H5Aclose(attr);
    H5Sclose(space);
}

struct LabelContext {
    const Units* units;
};

herr_t label_one(hid_t group, const char* name, const H5L_info_t*, void* data) {
    // Groups do not open as datasets (the run file has error printing off).
    hid_t set = H5Dopen2(group, name, H5P_DEFAULT);
    if (set < 0) return 0;
    if (H5Aexists(set, "units") == 0) {
        DatasetUnit u = dataset_unit(name, *static_cast<LabelContext*>(data)->units);
        // The kind column of events is text; of snapshots, a grain class number.
        hid_t type = H5Dget_type(set);
        if (H5Tget_class(type) == H5T_STRING) u = {"text", "text", 1.0};
        H5Tclose(type);
        put(set, "units", u.units);
        put(set, "si_units", u.si_units);
        put(set, "si_factor", u.si_factor);
    }
    H5Dclose(set);
    return 0;
}
}  // namespace

void label_datasets(std::int64_t group, const Units& units) {
    LabelContext context{&units};
    H5Literate(static_cast<hid_t>(group), H5_INDEX_NAME, H5_ITER_NATIVE, nullptr, label_one,
                &context);
}

namespace {
// Group attribute name -> its unit: nondimensional ones as the datasets'
// table says, the SI unit sizes in the SI unit their name ends in.
const std::map<std::string, std::string>& nondimensional_attribute() {
    static const std::map<std::string, std::string> table = {
        {"step", "steps"}, {"time", "t0"}, {"dt", "t0"},
        {"pressure_dx", "d̄"}, {"pressure_dz", "d̄"}, {"pressure_z0", "d̄"},
    };
    return table;
}
const std::map<std::string, std::string>& si_attribute() {
    static const std::map<std::string, std::string> table = {
        {"unit_length_m", "m"},    {"unit_mass_kg", "kg"},  {"unit_stress_pa", "Pa"},
        {"unit_time_s", "s"},      {"unit_velocity_m_s", "m/s"}, {"rho_s_kg_m3", "kg/m³"},
    };
    return table;
}

herr_t collect_name(hid_t, const char* name, const H5A_info_t*, void* data) {
    static_cast<std::vector<std::string>*>(data)->push_back(name);
    return 0;
}
}  // namespace

std::optional<DatasetUnit> attribute_unit(const std::string& name, const Units& units) {
    if (const auto it = nondimensional_attribute().find(name); it != nondimensional_attribute().end())
        return with_si(it->second, units);
    if (const auto it = si_attribute().find(name); it != si_attribute().end())
        return DatasetUnit{it->second, it->second, 1.0};
    return std::nullopt;
}

void label_attributes(std::int64_t object, const Units& units) {
    const hid_t o = static_cast<hid_t>(object);
    // Collected first: attributes are not added while HDF5 iterates over them.
    std::vector<std::string> names;
    hsize_t at = 0;
    H5Aiterate2(o, H5_INDEX_NAME, H5_ITER_NATIVE, &at, collect_name, &names);
    for (const std::string& name : names) {
        const auto u = attribute_unit(name, units);
        const std::string label = name + "_units";
        if (!u || H5Aexists(o, label.c_str()) > 0) continue;
        put(o, label.c_str(), u->units);
        put(o, (name + "_si_units").c_str(), u->si_units);
        put(o, (name + "_si_factor").c_str(), u->si_factor);
    }
}

}  // namespace gouge
