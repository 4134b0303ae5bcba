#pragma once
// The unit of every run-file dataset, by its name, so that a file read
// without our docs says what its numbers are: each dataset gets attributes
// `units` (the nondimensional unit, e.g. "E"), `si_units` ("Pa") and
// `si_factor` (multiply by it to get SI; the running scene's unit size).
#include <cstdint>
#include <optional>
#include <string>

#include "core/units.h"

namespace gouge {

struct DatasetUnit {
    std::string units;     // nondimensional unit ("E", "d̄/t0", "1", "steps", "text", ...)
    std::string si_units;  // its SI counterpart ("Pa", "m/s", ...)
    double si_factor = 1;  // SI value = stored value × si_factor (NaN: depends on the row)
};

// The unit of the dataset called `name` (any group); "1" for names it does
// not know, which a test keeps from happening.
DatasetUnit dataset_unit(const std::string& name, const Units& units);

// Labels every dataset directly inside `group` that has no `units` yet.
void label_datasets(std::int64_t group, const Units& units);  // group: an hid_t

// The unit of the group attribute called `name` if it carries a physical
// value (step, time, dt, spacings, the SI unit sizes); nullopt for those that
// do not (versions, flags, text).
std::optional<DatasetUnit> attribute_unit(const std::string& name, const Units& units);

// An attribute cannot carry attributes, so each physical attribute NAME of
// `object` (a group or the file) gets siblings NAME_units, NAME_si_units and
// NAME_si_factor, as datasets get units, si_units and si_factor.
void label_attributes(std::int64_t object, const Units& units);  // object: an hid_t

}  // namespace gouge
