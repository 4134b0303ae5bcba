#pragma once
// Core values to their protobuf messages (one place for field mapping).
#include "core/observe.h"
#include "core/units.h"
#include "core/grains/walls.h"
#include "gouge.pb.h"

namespace gouge::service {

void to_proto(const Loads& in, v1::Loads* out);
void to_proto(const Observables& in, v1::Observables* out);
void to_proto(const DepthProfiles& in, v1::DepthProfiles* out);
void to_proto(const Units& in, v1::Units* out);

}  // namespace gouge::service
