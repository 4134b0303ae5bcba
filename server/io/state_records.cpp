#include "io/state_records.h"

#include <cstring>
#include <set>

namespace gouge {

namespace {
constexpr char kMagicV1[8] = {'G', 'O', 'U', 'G', 'E', 'S', 'T', '1'};
constexpr char kMagicV2[8] = {'G', 'O', 'U', 'G', 'E', 'S', 'T', '2'};
constexpr const char* kChecksum = "checksum";
constexpr std::uint32_t kMaxNameBytes = 256;

template <class T>
void put(std::string& out, const T& v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

void put_header(std::string& out, const std::string& name, std::uint32_t element,
                std::uint64_t count) {
    put(out, static_cast<std::uint32_t>(name.size()));
    out += name;
    put(out, element);
    put(out, count);
}

// Reads the file front to back; each read first checks the bytes are there.
class Cursor {
  public:
    Cursor(const std::string& bytes, const std::string& shown) : bytes_(bytes), shown_(shown) {}
    std::size_t left() const { return bytes_.size() - at_; }
    std::size_t at() const { return at_; }
    template <class T>
    T take(const std::string& what) {
        if (left() < sizeof(T)) fail(what + ": the file ends inside it (truncated)");
        T v;
        std::memcpy(&v, bytes_.data() + at_, sizeof v);
        at_ += sizeof v;
        return v;
    }
    std::string take_bytes(std::size_t n, const std::string& what) {
        if (left() < n) fail(what + ": the file ends inside it (truncated)");
        std::string s = bytes_.substr(at_, n);
        at_ += n;
        return s;
    }
    [[noreturn]] void fail(const std::string& what) const {
        throw std::runtime_error("state file " + shown_ + ": " + what + " (at byte " +
                                 std::to_string(at_) + " of " + std::to_string(bytes_.size()) + ")");
    }

  private:
    const std::string& bytes_;
    const std::string& shown_;
    std::size_t at_ = 0;
};

bool printable(const std::string& name) {
    for (unsigned char c : name)
        if (c < 0x21 || c > 0x7e) return false;
    return !name.empty();
}
}  // namespace

std::uint64_t fnv1a64(const void* data, std::size_t n, std::uint64_t hash) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t k = 0; k < n; ++k) {
        hash ^= p[k];
        hash *= 0x100000001b3ULL;
    }
    return hash;
}

std::string encode_state_records(const std::vector<StateRecord>& records) {
    std::size_t size = sizeof kMagicV2;
    for (const StateRecord& r : records) size += 16 + r.name.size() + r.bytes.size();
    std::string out;
    out.reserve(size + 32);
    out.append(kMagicV2, sizeof kMagicV2);
    for (const StateRecord& r : records) {
        if (r.element == 0 || r.bytes.size() % r.element != 0)
            throw std::logic_error("state record " + r.name + ": bytes not a whole number of elements");
        put_header(out, r.name, r.element, r.bytes.size() / r.element);
        out += r.bytes;
    }
    const std::uint64_t sum = fnv1a64(out.data(), out.size());
    put_header(out, kChecksum, sizeof sum, 1);
    put(out, sum);
    return out;
}

std::vector<StateRecord> decode_state_records(const std::string& file_bytes,
                                              const std::string& shown) {
    Cursor in(file_bytes, shown);
    const std::string magic = in.take_bytes(sizeof kMagicV2, "the magic");
    const bool summed = magic == std::string(kMagicV2, sizeof kMagicV2);
    if (!summed && magic != std::string(kMagicV1, sizeof kMagicV1))
        in.fail("not a Gouge state file (the magic is not GOUGEST2 or GOUGEST1)");
    std::vector<StateRecord> records;
    std::set<std::string> names;
    bool checksum_seen = false;
    while (in.left() > 0) {
        if (checksum_seen) in.fail("bytes after the checksum record");
        const std::size_t header_at = in.at();
        const auto name_length = in.take<std::uint32_t>("a record's name length");
        if (name_length == 0 || name_length > kMaxNameBytes)
            in.fail("a record's name length is " + std::to_string(name_length) + "; allowed 1 to " +
                    std::to_string(kMaxNameBytes));
        StateRecord r;
        r.name = in.take_bytes(name_length, "a record's name");
        if (!printable(r.name)) in.fail("a record's name is not printable ASCII");
        r.element = in.take<std::uint32_t>("record '" + r.name + "' element size");
        if (r.element != 1 && r.element != 2 && r.element != 4 && r.element != 8)
            in.fail("record '" + r.name + "' element size is " + std::to_string(r.element) +
                    "; allowed 1, 2, 4 or 8");
        const auto count = in.take<std::uint64_t>("record '" + r.name + "' count");
        // Against the bytes left, before anything is allocated.
        if (count > in.left() / r.element)
            in.fail("record '" + r.name + "' claims " + std::to_string(count) + " elements of " +
                    std::to_string(r.element) + " bytes; " + std::to_string(in.left()) +
                    " bytes are left (truncated or corrupt)");
        if (summed && r.name == kChecksum) {
            if (r.element != 8 || count != 1) in.fail("the checksum record is not one u64");
            const auto stored = in.take<std::uint64_t>("the checksum");
            const std::uint64_t actual = fnv1a64(file_bytes.data(), header_at);
            if (stored != actual) in.fail("checksum mismatch: the file was changed or damaged");
            checksum_seen = true;
            continue;
        }
        r.bytes = in.take_bytes(static_cast<std::size_t>(count * r.element), "record '" + r.name + "'");
        if (!names.insert(r.name).second) in.fail("record '" + r.name + "' appears twice");
        records.push_back(std::move(r));
    }
    if (summed && !checksum_seen) in.fail("no checksum record at the end (truncated)");
    return records;
}

}  // namespace gouge
