#pragma once
// What the run file's writer and its readers share: an owning HDF5 handle,
// errors as exceptions naming what failed, the file's string type, and the
// count of rows a killed writer is known to have finished.
#include <hdf5.h>

#include <stdexcept>
#include <string>

namespace gouge::hdf5 {

[[noreturn]] inline void fail(const std::string& what) {
    throw std::runtime_error("run file: " + what);
}

inline hid_t check(hid_t id, const std::string& what) {
    if (id < 0) fail(what);
    return id;
}

// Owns an HDF5 identifier; the closer depends on its kind.
class Handle {
  public:
    Handle(hid_t id, herr_t (*closer)(hid_t)) : id_(id), closer_(closer) {}
    ~Handle() {
        if (id_ >= 0) closer_(id_);
    }
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    operator hid_t() const { return id_; }

  private:
    hid_t id_;
    herr_t (*closer_)(hid_t);
};

// Variable-length UTF-8 strings.
inline hid_t string_type() {
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    return t;
}

// The attribute on a group of columns that names how many of their rows are
// complete on disk. The writer raises it only after those rows were flushed
// (RunFile::flush), so a writer killed in the middle of a flush leaves
// columns that may be longer than it, or unequal, but never a counted row
// that is missing or zero-filled.
constexpr const char* kCommittedRows = "committed_rows";

}  // namespace gouge::hdf5
