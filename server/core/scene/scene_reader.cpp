#include "core/scene/scene_reader.h"

#include <sstream>

namespace gouge {

namespace {
const nlohmann::json& empty_object() {
    static const nlohmann::json empty = nlohmann::json::object();
    return empty;
}

std::string range_text(double lo, double hi, bool open_lo, bool open_hi) {
    std::ostringstream out;
    out.precision(6);
    const bool inf_hi = hi == std::numeric_limits<double>::infinity();
    out << "a finite number " << (open_lo ? "> " : ">= ") << lo;
    if (!inf_hi) out << " and " << (open_hi ? "< " : "<= ") << hi;
    return out.str();
}
}  // namespace

SceneReader::SceneReader(const nlohmann::json& object, std::string path)
    : object_(object), path_(std::move(path)) {
    if (!object_.is_object())
        throw SceneError(path_.empty() ? "<scene>" : path_, describe(object_), "expected a JSON object");
    for (const auto& item : object_.items()) known_.insert(item.key());
}

std::string SceneReader::key_path(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
}

std::string SceneReader::describe(const nlohmann::json& value) {
    std::string text = value.dump();
    if (text.size() > 60) text = text.substr(0, 57) + "...";
    return text;
}

bool SceneReader::has(const std::string& key) const { return object_.contains(key); }

double SceneReader::number(const std::string& key, double fallback, double lo, double hi,
                           bool open_lo, bool open_hi) {
    read_.insert(key);
    if (!object_.contains(key)) return fallback;
    const auto& value = object_.at(key);
    const std::string allowed = range_text(lo, hi, open_lo, open_hi);
    if (!value.is_number()) throw SceneError(key_path(key), describe(value), "expected " + allowed);
    const double x = value.get<double>();
    const bool below = open_lo ? !(x > lo) : !(x >= lo);
    const bool above = open_hi ? !(x < hi) : !(x <= hi);
    if (!std::isfinite(x) || below || above)
        throw SceneError(key_path(key), describe(value), "expected " + allowed);
    return x;
}

long SceneReader::integer(const std::string& key, long fallback, long lo, long hi) {
    read_.insert(key);
    if (!object_.contains(key)) return fallback;
    const auto& value = object_.at(key);
    const std::string allowed =
        "an integer from " + std::to_string(lo) + " to " + std::to_string(hi);
    if (!value.is_number_integer()) throw SceneError(key_path(key), describe(value), "expected " + allowed);
    const long long x = value.get<long long>();
    if (x < lo || x > hi) throw SceneError(key_path(key), describe(value), "expected " + allowed);
    return static_cast<long>(x);
}

std::string SceneReader::text(const std::string& key, const std::string& fallback,
                              const std::set<std::string>& allowed) {
    read_.insert(key);
    if (!object_.contains(key)) return fallback;
    const auto& value = object_.at(key);
    std::string choices;
    for (const auto& choice : allowed) choices += (choices.empty() ? "" : ", ") + choice;
    if (!value.is_string() || allowed.count(value.get<std::string>()) == 0)
        throw SceneError(key_path(key), describe(value), "expected one of: " + choices);
    return value.get<std::string>();
}

std::string SceneReader::free_text(const std::string& key, const std::string& fallback) {
    read_.insert(key);
    if (!object_.contains(key)) return fallback;
    const auto& value = object_.at(key);
    if (!value.is_string()) throw SceneError(key_path(key), describe(value), "expected a string");
    return value.get<std::string>();
}

bool SceneReader::flag(const std::string& key, bool fallback) {
    read_.insert(key);
    if (!object_.contains(key)) return fallback;
    const auto& value = object_.at(key);
    if (!value.is_boolean()) throw SceneError(key_path(key), describe(value), "expected true or false");
    return value.get<bool>();
}

SceneReader SceneReader::section(const std::string& key) {
    read_.insert(key);
    if (!object_.contains(key)) return SceneReader(empty_object(), key_path(key));
    return SceneReader(object_.at(key), key_path(key));
}

void SceneReader::finish() const {
    for (const auto& key : known_) {
        if (read_.count(key)) continue;
        std::string allowed;
        for (const auto& k : read_) allowed += (allowed.empty() ? "" : ", ") + k;
        throw SceneError(key_path(key), describe(object_.at(key)),
                         "unknown key; allowed here: " + allowed);
    }
}

}  // namespace gouge
