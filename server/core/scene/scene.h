#pragma once
// A scene: the complete, validated description of one simulated layer
// (grains, contact law, time step, loads, optional pore fluid). Parsed from
// JSON text; every value is checked at load time and a bad one is refused with
// a SceneError that names the key, the value and what is allowed.
//
// Inside a Scene everything is nondimensional (units.h); a scene written in SI
// is converted once by parse_scene().
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include "core/fluid/fluid_spec.h"
#include "core/units.h"

namespace gouge {

class SceneError : public std::runtime_error {
public:
    SceneError(std::string key, std::string value, std::string allowed)
        : std::runtime_error("scene key '" + key + "' = " + value + ": " + allowed),
          key_(std::move(key)) {}
    const std::string& key() const { return key_; }

private:
    std::string key_;
};

struct GrainSpec {
    int interior = 2000;          // grains between the walls
    double aspect = 1.0;          // l/h
    double d_std = 1.0;           // std of the Gaussian diameter law [d̄]
    double d_min = 0.8;           // truncation [d̄]
    double d_max = 1.2;           // truncation [d̄]
    std::uint64_t seed = 1;       // RNG seed of diameters, positions and velocities
    // "random": the packing compacted from random grains (packing.cpp).
    // "lattice": equal discs of d̄ in hexagonal rows between rows of equal
    // wall discs, a crystal with no rattlers and no rearrangement: an elastic
    // skeleton for checking the fluid's numerics (docs/fluid.md). Its box
    // holds whole rows: l = round(sqrt(interior·aspect·√3/2)) d̄, and the
    // count becomes the nearest whole number of rows.
    std::string layout = "random";
    bool lattice() const { return layout == "lattice"; }
};

struct ContactSpec {
    double k_n = 1.0;             // normal stiffness [E·d̄]
    double kt_over_kn = 0.5;      // tangential / normal stiffness
    double gamma_n = 0.5;         // normal damping: c = gamma_n·sqrt(k_n·m_ij)
    double mu_g = 0.5;            // grain friction coefficient
};

struct IntegrationSpec {
    double c_dt = 0.1;            // dt = c_dt·sqrt(m_min/k_n)
    double skin = 0.2;            // Verlet skin [d̄]
    // Threads of the step (0: not given; the program chooses, the core uses 1).
    // Not physics: any count gives the same bits, so it is in no hash and not
    // in scene_to_json.
    int threads = 0;
};

struct LoadSpec {
    double sigma_n = 1.0e-3;      // normal stress on the top wall [E]
    double tau = 0.2e-3;          // shear stress on the top wall [E]
    double p_inj = 0.0;           // reservoir pore pressure at the bottom wall [E] (wet only)
};

struct PreparationSpec {
    // Time step of the preparation, apart from the experiment's, so that every
    // setting of the time knobs (and every preset) starts from the same packing
    // and a comparison of them mixes in no packing noise. parse_scene's
    // default is this, or half the stability limit where that is lower.
    double c_dt = 0.1;
    double damping = 0.05;        // viscous damping rate of grains while compacting [1/t0]
    double ke_per_grain = 1e-12;  // static when mean kinetic energy per grain is below [E·d̄³]
    long max_steps = 400000;      // give up (error) after this many steps
};

struct Scene {
    std::string name = "custom";
    Units units;                  // SI size of the nondimensional units
    bool written_in_si = false;   // the file used SI values (reported back as such)
    GrainSpec grains;
    ContactSpec contact;
    IntegrationSpec integration;
    LoadSpec load;
    PreparationSpec preparation;
    std::optional<FluidSpec> fluid;  // absent: a dry scene
    // The speed knobs' preset the scene asked for ("" none): it sets c_dt and
    // n_f, and a scene that gives either otherwise is refused
    // (core/scene/accuracy_preset.h).
    std::string accuracy;

    // Derived quantities (pure functions of the above).
    double m_min() const;            // mass of the smallest grain [m̄]
    double dt() const;               // time step [t0]
    double c_dt_limit() const;       // stability limit of c_dt for this contact law
    double box_length() const;       // l [d̄], from the grain count and aspect
    double mean_d_squared() const;   // <d²> of the diameter law [d̄²]
    int wall_grains_per_row() const;
};

// Parses and validates a scene from JSON text. Throws SceneError.
Scene parse_scene(const std::string& json_text);
// The same for a scene recorded by a run (state files, checkpoints): what ran
// is its knobs, so a preset name that older builds recorded beside other
// time knobs (they let the knobs win) is dropped instead of refused.
Scene parse_recorded_scene(const std::string& json_text);

// Built-in scenes by name ("default", "dry-4k", "dry-4k-sliding", ...), as JSON
// text. Returns std::nullopt for an unknown name.
std::optional<std::string> builtin_scene_json(const std::string& name);
std::string builtin_scene_names();  // comma-separated, for messages

// A stable text form of the scene (nondimensional), used for hashing the
// preparation cache and for writing scene attributes.
std::string scene_to_json(const Scene& scene);

// Hash of everything that determines the prepared packing: not the time
// knobs of the experiment (c_dt, n_f, the preset), nor its loads or fluid.
std::uint64_t preparation_hash(const Scene& scene);

}  // namespace gouge
