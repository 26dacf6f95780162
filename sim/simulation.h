// The DEM engine: one ball and N powder particles in the vial frame (docs/model.md).
// State is structure-of-arrays; the step loop is a short named sequence (kick-drift, neighbour
// decision, forces, kick, observers) and every observer is switched on only when an output needs it.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cell_grid.h"
#include "contact.h"
#include "kinematics.h"
#include "scene.h"
#include "skin.h"
#include "vec3.h"

namespace millviz {

// Thrown when the state turns non-finite; names the step, body and quantity.
class NonFiniteError : public std::runtime_error {
 public:
  NonFiniteError(const std::string& what, long step, int body) : std::runtime_error(what), step(step), body(body) {}
  long step;
  int body;  // particle id, or -1 for the ball
};

// Thrown before running when an explicit contact class is beyond its stability limit.
class UnstableSchemeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Per-class stability and accuracy figures of a scene (what `millviz check` prints).
struct ClassReport {
  PairClass cls;
  ContactAnalysis analysis;
  std::string scheme;         // "explicit" or "exact"
  bool stable = false;        // stable with the scheme in use
  bool occurs = true;         // the class can occur in the scene (powder classes need particles)
  bool refuses() const { return occurs && !stable; }  // what makes run, check and convergence refuse
  NumericalCollision at_dt;   // restitution and contact time of the scheme at the scene's dt
};
// `numerical` adds e(dt) and t_c(dt) of an isolated collision (a short 1-D integration per class).
std::vector<ClassReport> stability_report(const Mechanics& s, bool numerical = true);
// Throws UnstableSchemeError listing every explicit class beyond its limit, with the largest stable dt;
// a class that cannot occur in the scene (ClassReport::occurs false) is not a reason to refuse it.
void require_stable(const Mechanics& s);

VialMotionParams vial_motion_params(const Mechanics& s);

// A ball-wall impact: a period during which the ball's surface is within impact_gap of one wall.
struct Impact {
  double t_start_s = 0, t_end_s = 0;   // [s]
  int wall = 0;                        // 0: base x = -L/2, 1: base x = +L/2, 2: lateral surface
  double normal_speed_m_s = 0;         // [m/s] ball speed towards the wall when the impact opens
  double normal_speed_after_m_s = 0;   // [m/s] ball speed away from the wall when the impact closes
  double ke_before_j = 0, ke_after_j = 0;  // [J] ball kinetic energy (vial frame) at open and close
  double min_gap_m = 0;                // [m] smallest ball-wall surface gap (negative: overlap)
  std::vector<int> compressed;         // particle ids overlapping both the ball and that wall
};
const char* wall_name(int wall);
int wall_index(const std::string& name);  // inverse of wall_name; throws on an unknown name

// Energy balance (docs/outputs.md, error indicators): E = kinetic + spring energy; W = work of the
// fictitious forces; D = dashpot dissipation. Residual = (E - E0) - W + D.
struct EnergyBalance {
  double kinetic_j = 0, spring_j = 0;       // [J] at the current step
  double work_fictitious_j = 0;             // [J] cumulative
  double dissipated_j = 0;                  // [J] cumulative
  double e0_j = 0;                          // [J] E at the start
  double max_abs_residual_j = 0;            // [J] over the run
  double residual_j() const { return kinetic_j + spring_j - e0_j - work_fictitious_j + dissipated_j; }
};

struct SimOptions {
  int threads = 1;
  bool energy_balance = false;  // computed only when requested
  bool track_ball_contacts = false;  // per-particle "last step in contact with the ball" (impact log)
};

class Simulation {
 public:
  // The engine takes only what moves bodies (scenes/scene.h Mechanics): never the reaction, outputs or images.
  Simulation(const Mechanics& scene, const SimOptions& opt);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  void step();  // advances one dt
  // Worker threads from the next step on (the results do not depend on the count).
  void set_threads(int threads);
  int threads() const { return opt_.threads; }
  long step_index() const { return step_; }
  double time_s() const { return static_cast<double>(step_) * dt_; }  // t = step dt, never accumulated
  const Mechanics& scene() const { return scene_; }
  int particle_count() const { return n_; }

  // Read-only view of one per-particle quantity, indexed by particle id (the engine keeps its arrays
  // in a spatial order that changes as it runs).
  class ById {
   public:
    ById(const std::vector<double>& v, const std::vector<int>& index_of) : v_(v), index_of_(index_of) {}
    double operator[](int id) const { return v_[index_of_[id]]; }
    std::size_t size() const { return v_.size(); }

   private:
    const std::vector<double>& v_;
    const std::vector<int>& index_of_;
  };
  // Positions [m] and velocities [m/s] in the vial frame, by particle id.
  ById x() const { return {x_, index_of_}; }
  ById y() const { return {y_, index_of_}; }
  ById z() const { return {z_, index_of_}; }
  ById vx() const { return {vx_, index_of_}; }
  ById vy() const { return {vy_, index_of_}; }
  ById vz() const { return {vz_, index_of_}; }
  Vec3 ball_position() const { return {bx_[0], bx_[1], bx_[2]}; }
  Vec3 ball_velocity() const { return {bv_[0], bv_[1], bv_[2]}; }
  double ball_kinetic_energy_j() const;

  // Test and tooling access: set a body's state (index -1 = ball).
  void set_body(int i, Vec3 pos, Vec3 vel);
  // Re-evaluates accelerations for the current state (after set_body).
  void refresh();
  // Rebuilds the neighbour list now (the step loop does it when the skin requires it).
  void build_neighbours();
  // Evaluates the accelerations for the current state (one force pass of the step loop).
  void compute_forces();

  // Step at which particle `id` last overlapped the ball (needs track_ball_contacts), else -1.
  long last_ball_contact_step(int id) const { return ball_contact_step_[index_of_[id]]; }
  // Signed surface gap [m] of particle i to wall w (0, 1: bases; 2: lateral); < 0 is overlap.
  double particle_wall_gap(int i, int wall) const;
  double ball_wall_gap(int wall) const;
  double ball_wall_normal_speed(int wall) const;  // [m/s] towards wall w

  const EnergyBalance& energy() const { return energy_; }
  // Largest overlap ratio seen so far per class: overlap / diameter of the smaller body.
  const std::array<double, kPairClassCount>& max_overlap_ratio() const { return max_overlap_; }
  long neighbour_builds() const { return builds_; }
  std::size_t neighbour_pairs() const;
  const std::vector<std::string>& notes() const { return notes_; }

  // Raw state for checkpoints: every array that determines the future, in a fixed order.
  std::vector<double> save_state() const;
  // `saved_step`: the step the state was saved at when it differs from `step` (a state branched to another
  // dt: `convergence`); the per-particle ball-contact steps are checked against it and moved to the new count.
  void load_state(long step, const std::vector<double>& state, long saved_step = -1);

 private:
  // Per-block results of each pass over the powder (blocks of kBlock bodies, summed in block order so
  // that the reductions do not depend on the thread count).
  struct DriftBlock {               // kick_drift
    double exact_dissipated_j = 0;  // [J] dissipated by the exact wall flows
    double work_old_j = 0;          // [J] first half of the fictitious work's trapezoid, F(n) . dx
    double dissipated_old_j = 0;    // [J] first half of the dashpot dissipation's trapezoid
    SkinMonitor skin;               // displacements since the last neighbour build
    bool non_finite = false;        // a position became NaN or inf
  };
  struct ForceBlock {                    // compute_forces
    double ball_force_n[3] = {0, 0, 0};  // [N] reaction of the powder on the ball
    double ball_dashpot_n[3] = {0, 0, 0};  // [N] its dashpot part
    double work_new_j = 0;               // [J] second half of the fictitious work's trapezoid, F(n+1) . dx
    double dissipated_new_j = 0;         // [J] second half of the dashpot dissipation's trapezoid
    double spring_j = 0;                 // [J] spring energy of the powder's contacts
  };
  struct BlockMaxOverlap {  // compute_forces: largest overlaps [m] per contact class
    double particle_particle_m = 0, particle_ball_m = 0, particle_wall_m = 0;
  };
  struct ContactForce;  // one particle's contact force and its dashpot part (simulation.cpp)

  void init_contacts();
  void init_state();
  void init_neighbour_grid();
  void kick_drift();
  DriftBlock kick_drift_block(int b);
  void kick();
  template <bool Energy, bool ExplicitWalls>
  void compute_forces_impl();
  template <bool Energy, bool ExplicitWalls>
  void powder_forces_block(int b, const FictitiousMap& F);
  template <bool Energy>
  void particle_particle_contacts(int i, ContactForce& f, double& spring_j, double& max_overlap_m) const;
  template <bool Energy>
  void particle_ball_contact(int i, ContactForce& f, ForceBlock& acc, double& max_overlap_m);
  template <bool Energy>
  void ball_forces(const VialFrameState& vs);
  void update_energy_after_kick();
  void check_finite_at(long step);
  void reorder_spatially();
  void fill_neighbour_lists();

  Mechanics scene_;
  SimOptions opt_;
  int n_ = 0;
  double dt_ = 0;
  long step_ = 0;
  VialMotionParams motion_;
  // geometry
  double H_ = 0, R_ = 0, r_ = 0, Rb_ = 0, m_ = 0, M_ = 0;
  ContactSet pp_, pb_, pw_, bw_;
  bool no_attraction_ = false;
  bool exact_pw_ = true, exact_bw_ = true;
  WallLaw pw_law_, bw_law_;
  // particle state (SoA)
  std::vector<double> x_, y_, z_, vx_, vy_, vz_, ax_, ay_, az_;
  std::vector<double> xb_, yb_, zb_;  // positions at the last neighbour build
  std::vector<int> id_, index_of_;    // internal index -> particle id, and back
  // ball
  double bx_[3] = {0, 0, 0}, bv_[3] = {0, 0, 0}, ba_[3] = {0, 0, 0};
  // neighbour list (full: each pair from both sides; filled into fixed-capacity blocks, then packed)
  double skin_ = 0, cutoff_ = 0;
  int nbr_cap_ = 48;
  std::vector<int> nbr_, nbr_count_;  // fill scratch: nbr_cap_ entries per body
  std::vector<int> nbr_start_, nbr_packed_;  // the lists packed: body i's at [nbr_start_[i], nbr_start_[i + 1])
  CellGrid grid_;                     // cells of twice the list cutoff over the vial
  std::vector<double> sorted_xyz_;    // [m] positions in the cell order of the last build (x, y, z per body)
  std::vector<int> cell_of_, octant_;  // per body at the last build: its cell and its 2x2x2 block
  long builds_ = 0;
  bool rebuild_forced_ = true;
  // observers' data
  std::vector<long> ball_contact_step_;
  std::vector<char> wall_flags_;  // per body: exact flow used this step against a base (1) / lateral (2)
  std::vector<double> flow_f_;    // per body: normal accelerations f(n) used by those flows [m/s^2]
  int ball_flags_ = 0;
  double ball_flow_f_[2] = {0, 0};
  bool parallel_ = false;
  // energy balance
  EnergyBalance energy_;
  std::vector<double> efx_, efy_, efz_, edx_, edy_, edz_;  // fictitious / dashpot accel at last evaluation
  std::vector<double> dxs_, dys_, dzs_;                    // displacement of the last drift
  double ball_ef_[3] = {0, 0, 0}, ball_ed_[3] = {0, 0, 0}, ball_dx_[3] = {0, 0, 0};
  double step_exact_dissipation_ = 0, step_work_old_ = 0, step_diss_old_ = 0;
  std::array<double, kPairClassCount> max_overlap_{};
  std::vector<std::string> notes_;
  // block partial results (fixed blocking keeps reductions independent of the thread count)
  static constexpr int kBlock = 256;
  static constexpr int kReorderEvery = 8;  // neighbour builds between spatial reorders
  int blocks_ = 1;
  std::vector<DriftBlock> drift_blocks_;
  std::vector<ForceBlock> force_blocks_;
  std::vector<BlockMaxOverlap> overlap_blocks_;
  std::vector<double> kinetic_blocks_;  // sum of v^2 [m^2/s^2] per block (update_energy_after_kick)
};

}  // namespace millviz
