// Reading a run file back (replay, tests). A writer killed in the middle of
// a flush may leave columns longer than the rows it finished, or of unequal
// length; only the rows a group's count names (hdf5::kCommittedRows), and
// never more than its shortest column holds, are read.
#include <hdf5.h>

#include <algorithm>
#include <string>
#include <vector>

#include "io/hdf5_handle.h"
#include "io/run_file.h"

namespace gouge {
namespace {
using hdf5::check;
using hdf5::fail;
using hdf5::Handle;

Handle open_file(const std::string& path) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by exceptions
    return Handle(check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "cannot open " + path),
                  H5Fclose);
}

Handle open_group(hid_t file, const char* name, const std::string& path) {
    return Handle(check(H5Gopen2(file, name, H5P_DEFAULT), path + " has no " + name), H5Gclose);
}

bool has(hid_t group, const char* name) { return H5Lexists(group, name, H5P_DEFAULT) > 0; }

hsize_t length_of(hid_t group, const char* name) {
    Handle set(check(H5Dopen2(group, name, H5P_DEFAULT), std::string("no dataset ") + name),
               H5Dclose);
    Handle space(H5Dget_space(set), H5Sclose);
    hsize_t n = 0;
    if (H5Sget_simple_extent_ndims(space) != 1) fail(std::string(name) + " is not a column");
    H5Sget_simple_extent_dims(space, &n, nullptr);
    return n;
}

// The rows of `group` a reader can trust: its committed count (files from
// before the count have none), and never more than any of `columns` holds.
hsize_t trusted_rows(hid_t group, const std::vector<std::string>& columns) {
    hsize_t n = HSIZE_UNDEF;
    for (const std::string& c : columns) n = std::min(n, length_of(group, c.c_str()));
    if (H5Aexists(group, hdf5::kCommittedRows) > 0) {
        Handle attr(H5Aopen(group, hdf5::kCommittedRows, H5P_DEFAULT), H5Aclose);
        long committed = 0;
        if (attr < 0 || H5Aread(attr, H5T_NATIVE_LONG, &committed) < 0)
            fail(std::string("cannot read ") + hdf5::kCommittedRows);
        n = std::min(n, static_cast<hsize_t>(std::max(0L, committed)));
    }
    return n == HSIZE_UNDEF ? 0 : n;
}

// The first `n` rows of a column into `out` (n values of `type`).
void read_rows(hid_t group, const char* name, hid_t type, hsize_t n, void* out) {
    if (n == 0) return;
    Handle set(check(H5Dopen2(group, name, H5P_DEFAULT), std::string("no dataset ") + name),
               H5Dclose);
    Handle file_space(H5Dget_space(set), H5Sclose);
    const hsize_t start = 0;
    H5Sselect_hyperslab(file_space, H5S_SELECT_SET, &start, nullptr, &n, nullptr);
    Handle memory_space(H5Screate_simple(1, &n, nullptr), H5Sclose);
    if (H5Dread(set, type, memory_space, file_space, H5P_DEFAULT, out) < 0)
        fail(std::string("cannot read ") + name);
}

template <class T>
std::vector<T> read_column(hid_t group, const char* name, hid_t type, hsize_t n) {
    std::vector<T> v(n);
    read_rows(group, name, type, n, v.data());
    return v;
}

std::vector<std::string> read_strings(hid_t group, const char* name, hsize_t n) {
    Handle type(hdf5::string_type(), H5Tclose);
    std::vector<char*> raw(n, nullptr);
    read_rows(group, name, type, n, raw.data());
    std::vector<std::string> out;
    for (char* s : raw) out.emplace_back(s ? s : "");
    if (n) {
        Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose);
        H5Dvlen_reclaim(type, space, H5P_DEFAULT, raw.data());
    }
    return out;
}
}  // namespace

std::vector<JournalRow> read_journal(const std::string& path) {
    Handle file = open_file(path);
    Handle group = open_group(file, "journal", path);
    // Files written before the client column have none: their commands came
    // from unauthenticated clients. Files from before the series_rows and
    // state_hash columns: no place among the series rows, no hash.
    const bool clients_kept = has(group, "client"), places_kept = has(group, "series_rows"),
               hashes_kept = has(group, "state_hash");
    std::vector<std::string> read = {"step", "time", "request_id", "command", "request"};
    if (clients_kept) read.push_back("client");
    if (places_kept) read.push_back("series_rows");
    if (hashes_kept) read.push_back("state_hash");
    const hsize_t n = trusted_rows(group, read);
    const auto steps = read_column<long>(group, "step", H5T_NATIVE_LONG, n);
    const auto times = read_column<double>(group, "time", H5T_NATIVE_DOUBLE, n);
    const auto ids = read_column<std::uint64_t>(group, "request_id", H5T_NATIVE_UINT64, n);
    const auto commands = read_strings(group, "command", n);
    const auto requests = read_strings(group, "request", n);
    std::vector<std::string> clients(n);
    std::vector<long> series_rows(n, -1);
    std::vector<std::uint64_t> hashes(n, 0);
    if (clients_kept) clients = read_strings(group, "client", n);
    if (places_kept) series_rows = read_column<long>(group, "series_rows", H5T_NATIVE_LONG, n);
    if (hashes_kept)
        hashes = read_column<std::uint64_t>(group, "state_hash", H5T_NATIVE_UINT64, n);
    std::vector<JournalRow> rows(n);
    for (hsize_t k = 0; k < n; ++k)
        rows[k] = {steps[k],    times[k],   ids[k],         commands[k],
                   requests[k], clients[k], series_rows[k], hashes[k]};
    return rows;
}

std::vector<HashRow> read_hashes(const std::string& path) {
    Handle file = open_file(path);
    if (!has(file, "hashes")) return {};
    Handle group = open_group(file, "hashes", path);
    const hsize_t n = trusted_rows(group, {"step", "time", "state_hash"});
    const auto steps = read_column<long>(group, "step", H5T_NATIVE_LONG, n);
    const auto times = read_column<double>(group, "time", H5T_NATIVE_DOUBLE, n);
    const auto hashes = read_column<std::uint64_t>(group, "state_hash", H5T_NATIVE_UINT64, n);
    std::vector<HashRow> rows(n);
    for (hsize_t k = 0; k < n; ++k) rows[k] = {steps[k], times[k], hashes[k]};
    return rows;
}

std::vector<Observables> read_series(const std::string& path) {
    Handle file = open_file(path);
    Handle group = open_group(file, "series", path);
    const auto columns = series_columns();
    std::vector<std::string> names = {"step"};
    for (const auto& column : columns) names.push_back(column.first);
    const hsize_t n = trusted_rows(group, names);
    std::vector<Observables> rows(n);
    const auto steps = read_column<long>(group, "step", H5T_NATIVE_LONG, n);
    for (hsize_t r = 0; r < n; ++r) rows[r].step = steps[r];
    for (const auto& [name, member] : columns) {
        const auto values = read_column<double>(group, name.c_str(), H5T_NATIVE_DOUBLE, n);
        for (hsize_t r = 0; r < n; ++r) rows[r].*member = values[r];
    }
    return rows;
}

}  // namespace gouge
