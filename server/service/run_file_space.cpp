#include "service/run_file_space.h"

#include <sys/statvfs.h>

#include <algorithm>
#include <limits>

namespace gouge::service {

namespace {
// io/run_file.cpp: chunks of 1024 8-byte values; 26 series columns (with
// step), 5 wide and 2 narrow datasets per profile group, 6 journal and 5 event
// columns.
constexpr std::uint64_t kChunkBytes = 1024 * 8;
constexpr std::uint64_t kSeriesDatasets = 26;
constexpr std::uint64_t kMetadata = 64 * 1024;

// New chunks that `rows` appended rows may need: the chunk the last rows
// went into is already on disk, so at most rows / rows_per_chunk + 1.
std::uint64_t chunks(std::uint64_t rows, std::uint64_t rows_per_chunk) {
    return rows / rows_per_chunk + 1;
}
}  // namespace

std::uint64_t burst_bytes(const BurstSize& b) {
    std::uint64_t bytes = kMetadata;
    if (b.series_rows) bytes += kSeriesDatasets * kChunkBytes * chunks(b.series_rows, 1024);
    if (b.profile_rows) {
        // Wide rows: a chunk holds 1024 values (at least one row).
        const std::uint64_t bins = std::max<std::uint64_t>(1, b.profile_bins);
        const std::uint64_t per_chunk = std::max<std::uint64_t>(1, 1024 / bins);
        const std::uint64_t chunk = 8 * per_chunk * bins;
        bytes += 5 * chunk * chunks(b.profile_rows, per_chunk) + 2 * kChunkBytes * chunks(b.profile_rows, 1024);
    }
    if (b.text_bytes) bytes += 2 * b.text_bytes + 11 * kChunkBytes * 2;
    // A snapshot is a group of fixed-size datasets plus its XDMF rewrite.
    bytes += 2 * b.snapshot_bytes;
    return bytes;
}

std::uint64_t free_bytes(const std::string& path) {
    struct statvfs st {};
    if (::statvfs(path.c_str(), &st) != 0) return std::numeric_limits<std::uint64_t>::max();
    return static_cast<std::uint64_t>(st.f_bavail) * st.f_frsize;
}

}  // namespace gouge::service
