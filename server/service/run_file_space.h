#pragma once
// How much disk the run file's next burst may take, reserved before it is
// written (RunFile::reserve): an HDF5 file whose write fails part-way through
// a flush may be left inconsistent, so the recorder stops while a burst still
// fits, with a margin.
#include <cstdint>
#include <string>

namespace gouge::service {

struct BurstSize {
    std::uint64_t series_rows = 0, profile_rows = 0;
    std::uint64_t profile_bins = 0;  // the widest profile rows
    std::uint64_t snapshot_bytes = 0, text_bytes = 0;  // journal and event strings
};

// An upper estimate of the bytes a burst adds to the file [bytes]: its raw
// data, a fresh chunk for every extendable dataset it touches, and metadata.
std::uint64_t burst_bytes(const BurstSize& b);

// Bytes an unprivileged writer may still use on the disk holding `path`
// (statvfs f_bavail), for file systems that cannot reserve; UINT64_MAX if
// that cannot be told.
std::uint64_t free_bytes(const std::string& path);

// Free space always kept beyond a burst's estimate [bytes].
constexpr std::uint64_t kDiskMargin = 128 * 1024;

}  // namespace gouge::service
