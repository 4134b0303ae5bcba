#pragma once
// The framing of a state file (io/state_file.h), apart from what the records
// mean: magic, named records, and a checksum over everything before it.
//
//   "GOUGEST2"                        magic (GOUGEST1: the same without checksum)
//   per record: u32 name length, name, u32 element size, u64 count, element×count bytes
//   last record "checksum": element 8, count 1, the FNV-1a 64 of every byte before
//   its own header; nothing may follow it
//
// FNV-1a changes its whole state at every byte through an invertible step, so
// any one changed byte (any bit flip) always changes the sum. Files from
// before the checksum (GOUGEST1, prepared packings in older caches) are read
// without it, and checked record by record like the rest.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace gouge {

struct StateRecord {
    std::string name;
    std::uint32_t element = 1;  // bytes per element
    std::string bytes;          // element × count bytes
};

// The whole file's bytes, checksum last.
std::string encode_state_records(const std::vector<StateRecord>& records);

// The records of a file's bytes. Every length is checked against the bytes
// left before anything is allocated; a bad magic, a record name that is not
// printable or repeats, an element size other than 1, 2, 4 or 8, a count that
// does not fit, a missing or wrong checksum or bytes after it are refused.
// Throws std::runtime_error("state file SHOWN: ...").
std::vector<StateRecord> decode_state_records(const std::string& file_bytes,
                                              const std::string& shown);

// FNV-1a 64 of `n` bytes, continuing from `hash`.
std::uint64_t fnv1a64(const void* data, std::size_t n,
                      std::uint64_t hash = 0xcbf29ce484222325ULL);

}  // namespace gouge
