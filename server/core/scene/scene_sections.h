#pragma once
// parse_scene's readers, one per section of a scene's JSON, in the order
// parse_scene calls them (each may read what the earlier ones set: the
// units' scales, the grains' sizes for the stability limit, the preset).
// Each refuses what its section gets wrong by key, value and what is
// allowed (SceneError).
#include <nlohmann/json.hpp>

#include "core/scene/accuracy_preset.h"
#include "core/scene/scene.h"
#include "core/scene/scene_reader.h"

namespace gouge {

// Solid area fraction of a dense, sheared 2D polydisperse packing; used only to
// size the box for a requested grain count (the real value is measured).
constexpr double kDenseAreaFraction = 0.82;

void read_units(SceneReader& top, Scene& s);
void read_grains(SceneReader& top, Scene& s);
void read_contact(SceneReader& top, Scene& s);
// The time step (c_dt, dt or steps_per_collision) against the preset:
// a recorded scene whose step is not its preset's drops the preset's name.
void read_integration(SceneReader& top, const nlohmann::json& root, bool recorded, const AccuracyPreset*& preset,
                      Scene& s);
void read_load(SceneReader& top, const nlohmann::json& root, Scene& s);
void read_preparation(SceneReader& top, Scene& s);
// The fluid section, if any (n_f against the preset, as the time step).
void read_fluid(SceneReader& top, const nlohmann::json& root, bool recorded, const AccuracyPreset*& preset,
                Scene& s);

}  // namespace gouge
