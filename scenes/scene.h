// Typed, validated representation of a millviz scene (TOML). All quantities are SI; the unit of
// every field is in its name or its comment. A Scene is pure data: no simulation state.
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace millviz {

// Error in a scene file or scene value. The message names file:line, key, value and accepted range.
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A linear spring-dashpot parameter set, Eq. (1) of the paper: N = -kappa*eps - gamma*d(eps)/dt.
struct ContactSet {
  double kappa_kg_s2 = 0;  // [kg/s^2] spring constant
  double gamma_kg_s = 0;   // [kg/s]   damping coefficient
};

// The four contact classes of the model.
enum class PairClass { BallWall = 0, ParticleWall = 1, ParticleParticle = 2, ParticleBall = 3 };
inline constexpr int kPairClassCount = 4;
const char* pair_class_name(PairClass c);  // "ball-wall", ...

// How a wall contact is integrated: explicit velocity Verlet force, or exact integration of the
// linear spring-dashpot over each step (unconditionally stable).
enum class WallScheme { Explicit, Exact };
const char* wall_scheme_name(WallScheme s);

// When a contact ends: at zero overlap (default; the dashpot may pull), or as soon as the total
// normal force would become attractive.
enum class ContactEnd { ZeroOverlap, NoAttraction };

// The scene in sections, one struct per group of keys (docs/scenes.md); a Scene is all of them, and each
// part of millviz takes the sections it uses: the engine (sim/simulation.h) takes Mechanics only, the
// bodies and how they move, and so never sees the reaction, the outputs, the camera or the encoder.
struct SceneIdentity {
  std::string name;         // scene name (file stem)
  std::string source;       // where it was read from (file path, or "<embedded>/name.toml")
  std::string description;  // free text
};

// [vial] Cylinder, vial frame: origin at the centre, x along the axis.
struct VialKeys {
  double vial_radius_m = 0;  // [m] inner radius
  double vial_length_m = 0;  // [m] inner length (bases at x = +-length/2)
};

// [kinematics] docs/model.md, vial motion: R(t) = R_Y(theta) R_Z(alpha).
struct KinematicsKeys {
  double frequency_hz = 0;              // [Hz] swing frequency nu
  double theta0_rad = 0;                // [rad] vertical swing amplitude theta0
  double alpha0_rad = 0;                // [rad] horizontal swing amplitude alpha0
  double arm_length_m = 0;              // [m] fulcrum to vial centre L
  double phase_rad = 0;                 // [rad] phase phi of alpha(t)
  double k_alpha = 1;                   // [-] frequency ratio of alpha to theta
  double lateral_amplitude_m = 0;       // [m] the fulcrum's sideways translation a cos(w t + phi_lat) (0: the paper's)
  double lateral_phase_rad = 0;         // [rad] phi_lat
  std::array<double, 3> gravity_m_s2{};  // [m/s^2] gravity in the inertial frame (0 = off)
};

// [charge]
struct ChargeKeys {
  int particle_count = 0;           // [-]
  double particle_diameter_m = 0;   // [m]
  double particle_mass_kg = 0;      // [kg]
  double ball_diameter_m = 0;       // [m]
  double ball_mass_kg = 0;          // [kg]
};

// [initial] ordered array at rest; the vial starts at an inversion point (t = 0).
struct InitialKeys {
  double lattice_spacing_m = 0;            // [m] centre-to-centre spacing of the particle array
  double block_x_min_m = 0;                // [m] x of the first particle layer
  double block_radius_m = 0;               // [m] radius of the disc that holds each layer
  std::array<double, 3> ball_position_m{};  // [m] initial ball centre
  double initial_jitter_m = 0;             // [m] each body's start displaced by up to this per axis, drawn with the seed
};

// [contacts]
struct ContactKeys {
  ContactSet wall_set;      // the paper's "reactor wall" set
  ContactSet particle_set;  // the paper's "particles and milling ball" set
  std::string reading;      // "design" or "literal": which assignment table is used
  std::array<ContactSet, kPairClassCount> pair{};  // resolved parameters per PairClass
  std::array<std::string, kPairClassCount> pair_set_name{};  // "wall" or "particle" per class
  ContactEnd contact_end = ContactEnd::ZeroOverlap;
};

// [integration], the keys that move bodies (t_end_s, the run's length, is in RunKeys)
struct IntegrationKeys {
  double dt_s = 0;                        // [s] time step
  WallScheme wall_scheme = WallScheme::Exact;  // for both wall classes
  double neighbour_skin_m = 0;            // [m] Verlet-list skin
  std::uint64_t seed = 0;                 // [-] seed of every random choice
};

// What moves bodies: the sections the mechanical input hash covers (docs/scenes.md, effect "mechanics").
struct Mechanics : SceneIdentity, VialKeys, KinematicsKeys, ChargeKeys, InitialKeys, ContactKeys, IntegrationKeys {
  // Derived quantities (not keys).
  double half_length_m() const { return 0.5 * vial_length_m; }
  double particle_radius_m() const { return 0.5 * particle_diameter_m; }
  double ball_radius_m() const { return 0.5 * ball_diameter_m; }
  double period_s() const { return 1.0 / frequency_hz; }
  double effective_mass_kg(PairClass c) const;  // [kg] reduced mass of the class
};

// How long a run is: [integration] t_end_s without the reaction, [reaction] max_time_s with it.
struct RunKeys {
  double t_end_s = 0;               // [s] default simulated time of `run`
  double max_time_s = 0;            // [s] horizon of a reaction run
};

// [reaction] Eqs. (2)-(3) and the propagation rules of the paper.
struct ReactionKeys {
  bool reaction_enabled = true;     // run the reaction model with the mechanics
  double rate_constant_per_s = 0;   // [1/s] k of Eq. (2) (applied to time in s, docs/model.md "Reaction")
  double avrami_exponent = 0;       // [-] n of Eq. (2)
  double ignition_gap_m = 0;        // [m] d_ig, surface gap
  double alpha_min = 0;             // [-] lower window threshold; alpha_max = 1 - alpha_min
  double relaxation_periods = 0;    // [swing periods] no ignition before this time
  int check_interval_steps = 1;     // [steps] propagation check interval
};

// [output]
struct OutputKeys {
  std::vector<double> snapshot_times_s;   // [s] VTK snapshots
  int snapshot_count = 0;                 // VTK snapshots evenly spaced over the simulated time, besides those
  std::vector<double> histogram_times_s;  // [s] x-coordinate histograms
  double histogram_bin_m = 0;             // [m] bin width of the histograms
  bool impact_log = true;                 // write impacts.csv
  double impact_gap_m = 0;                // [m] ball-wall surface gap that opens/closes an impact
  bool energy_balance = true;             // track the energy balance (manifest indicator)
  bool compactness_log = true;            // write compactness.csv (near-wall fraction, x-extent, every 0.1 ms)
  double alpha_cum_interval_s = 0;        // [s] time grid of alpha_cum.csv
};

// [render] images and video frames (docs/outputs.md "Video and stills")
struct RenderKeys {
  std::string camera = "side";            // "side", "oblique" or "axial"
  int width_px = 1280, height_px = 720;   // [px]
  int msaa_samples = 0;                   // [samples per pixel] 0: off
};

// [video]
struct VideoKeys {
  double frame_interval_s = 1e-3;         // [s] simulated time between frames
  int frame_rate_hz = 30;                 // [frames/s] of the MP4
  int encoder_threads = 2;                // [threads] libx264 (fixed: the bytes depend on it)
  int crf = 18;                           // [-] x264 constant rate factor
  std::string x264_preset = "veryfast";   // x264 speed preset, "ultrafast" .. "veryslow"
};

// A whole scene: every section.
struct Scene : Mechanics, RunKeys, ReactionKeys, OutputKeys, RenderKeys, VideoKeys {};

// One source text of a scene: its display path and contents.
struct SceneText {
  std::string path;  // shown in messages, e.g. "scenes/run01.toml"
  std::string text;
};

// Names of the scenes compiled into the binary (run01..run16, base), and their texts.
const std::vector<std::string>& embedded_scene_names();
const SceneText* find_embedded_scene(const std::string& name);

// Loads a scene by embedded name ("run01") or by path (anything with '/' or ending in ".toml").
// `base = "name"` in a file inherits from an embedded scene or from a file relative to it.
// Throws SceneError with file:line, key, value and range.
Scene load_scene(const std::string& name_or_path);
Scene parse_scene(const SceneText& text);  // for in-memory scenes (tests)
// The embedded scene `base_name` with `keys` (a file's text without a base key) laid over it, named
// `name`; a message about a key names keys.path and the key's line there.
Scene load_scene_over(const std::string& base_name, const SceneText& keys, const std::string& name);

// A key set by a caller over a keys text: [section] key = value (value as TOML text, e.g. "3" or "\"literal\"").
struct KeyValue {
  std::string section, key, value;
};
// The text of a variant scene: `base = "base_ref"`, the TOML `keys` laid over it (a file's text without a base
// key, e.g. a study point's keys) and the keys of `set` (an ensemble's seed and reading). A key that both
// give, or a base key in `keys`, is refused (SceneError naming keys.path:line); the values are not checked
// here (the scene loader checks them when it reads the text).
std::string overlay_scene_text(const std::string& base_ref, const SceneText& keys, const std::vector<KeyValue>& set);

// Resolved parameters as a flat list of (key, value-as-text, unit) for manifests and `check`.
struct ResolvedParameter {
  std::string key, value, unit;
};
std::vector<ResolvedParameter> resolved_parameters(const Scene& s);

// One key of the scene schema, for people: docs/scenes.md and `millviz list --keys`.
struct SceneKeyDoc {
  std::string section, name;  // TOML table ("" at the top level) and key
  std::string type, unit, range;  // range: as error messages give it, or the accepted values
  std::string default_text;   // its value in scenes/base.toml ("" for derived rows)
  std::string effect;         // "mechanics", "run length", "reaction", "outputs", "images", "video"
  std::string doc;
};
std::vector<SceneKeyDoc> scene_schema();
std::string scene_schema_markdown();  // docs/scenes.md

// Stable digest of the inputs that determine the mechanics (geometry, charge, contacts,
// kinematics, dt, seed, initial state): equal for scenes that share a trajectory.
std::string mechanical_input_hash(const Scene& s);
// Digest of every resolved parameter.
std::string full_input_hash(const Scene& s);

}  // namespace millviz
