#include "simulation.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "initial_state.h"
#include "io.h"

namespace millviz {

const char* wall_name(int wall) {
  switch (wall) {
    case 0: return "base-";
    case 1: return "base+";
    case 2: return "lateral";
  }
  return "?";
}

int wall_index(const std::string& name) {
  for (int w = 0; w < 3; ++w)
    if (name == wall_name(w)) return w;
  throw std::runtime_error("unknown wall \"" + name + "\" (accepted: base-, base+, lateral)");
}

VialMotionParams vial_motion_params(const Mechanics& s) {
  VialMotionParams p;
  p.frequency_hz = s.frequency_hz;
  p.theta0_rad = s.theta0_rad;
  p.alpha0_rad = s.alpha0_rad;
  p.arm_length_m = s.arm_length_m;
  p.phase_rad = s.phase_rad;
  p.k_alpha = s.k_alpha;
  p.lateral_amplitude_m = s.lateral_amplitude_m;
  p.lateral_phase_rad = s.lateral_phase_rad;
  p.gravity_inertial_m_s2 = Eigen::Vector3d(s.gravity_m_s2[0], s.gravity_m_s2[1], s.gravity_m_s2[2]);
  return p;
}

namespace {
// Whether a pair class can occur in the scene at all: powder classes need particles (two for
// particle-particle). A class that cannot occur is not a reason to refuse the scene.
bool class_occurs(const Mechanics& s, PairClass c) {
  switch (c) {
    case PairClass::BallWall: return true;
    case PairClass::ParticleParticle: return s.particle_count >= 2;
    default: return s.particle_count >= 1;
  }
}
}  // namespace

std::vector<ClassReport> stability_report(const Mechanics& s, bool numerical) {
  std::vector<ClassReport> out;
  for (int c = 0; c < kPairClassCount; ++c) {
    auto cls = static_cast<PairClass>(c);
    ClassReport r;
    r.cls = cls;
    const auto& set = s.pair[c];
    const double m = s.effective_mass_kg(cls);
    r.analysis = analyse_contact(set.kappa_kg_s2, set.gamma_kg_s, m, s.dt_s);
    const bool wall = cls == PairClass::BallWall || cls == PairClass::ParticleWall;
    const bool exact = wall && s.wall_scheme == WallScheme::Exact;
    r.scheme = exact ? "exact" : "explicit";
    r.stable = exact || r.analysis.explicit_stable;
    r.occurs = class_occurs(s, cls);
    const bool no_attr = s.contact_end == ContactEnd::NoAttraction;
    if (numerical && r.stable) r.at_dt = numerical_collision(set.kappa_kg_s2, set.gamma_kg_s, m, s.dt_s, exact, no_attr, 8);
    out.push_back(r);
  }
  return out;
}

void require_stable(const Mechanics& s) {
  std::ostringstream msg;
  bool bad = false;
  for (const auto& r : stability_report(s, false)) {
    if (!r.refuses()) continue;
    bad = true;
    msg << "\n  " << pair_class_name(r.cls) << ": explicit integration is unstable at dt = " << fmt(s.dt_s)
        << " s (omega0 dt = " << fmt(r.analysis.omega0_dt) << ", gamma dt/m = " << fmt(r.analysis.gamma_dt_m)
        << "); largest stable dt = " << fmt(r.analysis.explicit_dt_max) << " s";
  }
  if (bad) {
    throw UnstableSchemeError(s.source + ": refused, the explicit scheme is unstable:" + msg.str() +
                              "\n  use [integration] wall_scheme = \"exact\" (stable for any dt) for wall classes, "
                              "or a dt below the limit");
  }
}

namespace {
// Runs f(k) for k in [0, n): split over the OpenMP threads when `parallel`, else a plain loop (no
// OpenMP region at all, which matters for tiny scenes). Every f(k) is independent, so the results do
// not depend on the split.
template <class F>
inline void for_each_index(int n, bool parallel, F&& f) {
  if (parallel) {
#pragma omp parallel for schedule(static)
    for (int k = 0; k < n; ++k) f(k);
  } else {
    for (int k = 0; k < n; ++k) f(k);
  }
}
}  // namespace

namespace {
constexpr int kWallBaseMinus = 0, kWallBasePlus = 1, kWallLateral = 2;
}

Simulation::Simulation(const Mechanics& scene, const SimOptions& opt) : scene_(scene), opt_(opt) {
  require_stable(scene_);
  n_ = scene_.particle_count;
  dt_ = scene_.dt_s;
  motion_ = vial_motion_params(scene_);
  init_contacts();
  init_state();
  init_neighbour_grid();
  if (opt_.threads > 0) omp_set_num_threads(opt_.threads);
  build_neighbours();
  refresh();
}

void Simulation::init_contacts() {
  H_ = scene_.half_length_m();
  R_ = scene_.vial_radius_m;
  r_ = scene_.particle_radius_m();
  Rb_ = scene_.ball_radius_m();
  m_ = scene_.particle_mass_kg;
  M_ = scene_.ball_mass_kg;
  bw_ = scene_.pair[int(PairClass::BallWall)];
  pw_ = scene_.pair[int(PairClass::ParticleWall)];
  pp_ = scene_.pair[int(PairClass::ParticleParticle)];
  pb_ = scene_.pair[int(PairClass::ParticleBall)];
  no_attraction_ = scene_.contact_end == ContactEnd::NoAttraction;
  exact_pw_ = exact_bw_ = scene_.wall_scheme == WallScheme::Exact;
  pw_law_.init(pw_.kappa_kg_s2, pw_.gamma_kg_s, m_, dt_, no_attraction_);
  bw_law_.init(bw_.kappa_kg_s2, bw_.gamma_kg_s, M_, dt_, no_attraction_);
}

void Simulation::init_state() {
  // Initial ordered array and ball (docs/model.md, initial state); ids equal internal indices at first.
  InitialState st = initial_state(scene_);
  x_ = std::move(st.x);
  y_ = std::move(st.y);
  z_ = std::move(st.z);
  bx_[0] = st.ball.x, bx_[1] = st.ball.y, bx_[2] = st.ball.z;
  for (auto& note : st.notes) notes_.push_back(std::move(note));
  vx_.assign(n_, 0.0);
  vy_.assign(n_, 0.0);
  vz_.assign(n_, 0.0);
  ax_.assign(n_, 0.0);
  ay_.assign(n_, 0.0);
  az_.assign(n_, 0.0);
  xb_ = x_;
  yb_ = y_;
  zb_ = z_;
  ball_contact_step_.assign(n_, -1);
  id_.resize(n_);
  index_of_.resize(n_);
  for (int i = 0; i < n_; ++i) id_[i] = index_of_[i] = i;
  wall_flags_.assign(n_, 0);
  flow_f_.assign(2 * static_cast<std::size_t>(n_), 0.0);
  parallel_ = n_ >= 1024 && opt_.threads > 1;  // the same arithmetic either way; threads only split the loops
  blocks_ = std::max((n_ + kBlock - 1) / kBlock, 1);
  drift_blocks_.assign(blocks_, {});
  force_blocks_.assign(blocks_, {});
  overlap_blocks_.assign(blocks_, {});
  kinetic_blocks_.assign(blocks_, 0.0);
  if (opt_.energy_balance) {
    for (auto* v : {&efx_, &efy_, &efz_, &edx_, &edy_, &edz_, &dxs_, &dys_, &dzs_}) v->assign(n_, 0.0);
  }
}

void Simulation::init_neighbour_grid() {
  // Cells of twice the list cutoff over the vial and one cell beyond it (see build_neighbours).
  skin_ = scene_.neighbour_skin_m;  // [m]
  cutoff_ = 2.0 * r_ + skin_;       // [m] list cutoff: contact distance plus skin
  const double cell = 2.0 * cutoff_;
  std::array<double, 3> lo{};
  std::array<int, 3> cells{};
  for (int d = 0; d < 3; ++d) {
    const double half = d == 0 ? H_ : R_;
    lo[d] = -half - cell;
    cells[d] = static_cast<int>(std::ceil(2 * (half + cell) / cell)) + 1;
  }
  const long ncells = static_cast<long>(cells[0]) * cells[1] * cells[2];
  if (ncells > 50000000L)
    throw SceneError(scene_.source + ": neighbour grid of " + std::to_string(ncells) +
                     " cells is too large; raise [integration] neighbour_skin_m");
  grid_ = CellGrid(lo, cell, cells);
  cell_of_.assign(n_, 0);
  octant_.assign(n_, 0);
  nbr_count_.assign(n_, 0);
}

Simulation::~Simulation() = default;

void Simulation::set_threads(int threads) {
  opt_.threads = std::max(threads, 1);
  omp_set_num_threads(opt_.threads);  // for the parallel regions this (the stepping) thread opens
  parallel_ = n_ >= 1024 && opt_.threads > 1;  // as init_state has it
}

double Simulation::ball_kinetic_energy_j() const {
  return 0.5 * M_ * (bv_[0] * bv_[0] + bv_[1] * bv_[1] + bv_[2] * bv_[2]);
}

void Simulation::set_body(int i, Vec3 p, Vec3 v) {
  if (i < 0) {
    bx_[0] = p.x, bx_[1] = p.y, bx_[2] = p.z;
    bv_[0] = v.x, bv_[1] = v.y, bv_[2] = v.z;
  } else {
    const int k = index_of_[i];
    x_[k] = p.x, y_[k] = p.y, z_[k] = p.z;
    vx_[k] = v.x, vy_[k] = v.y, vz_[k] = v.z;
  }
  rebuild_forced_ = true;
}

void Simulation::refresh() {
  build_neighbours();
  compute_forces();
  if (opt_.energy_balance) {
    step_work_old_ = step_diss_old_ = step_exact_dissipation_ = 0;
    update_energy_after_kick();
    energy_.e0_j = energy_.kinetic_j + energy_.spring_j;
    energy_.work_fictitious_j = energy_.dissipated_j = energy_.max_abs_residual_j = 0;
  }
}

double Simulation::particle_wall_gap(int id, int wall) const {
  const int i = index_of_[id];
  if (wall == kWallBaseMinus) return (x_[i] + H_) - r_;
  if (wall == kWallBasePlus) return (H_ - x_[i]) - r_;
  return R_ - std::hypot(y_[i], z_[i]) - r_;
}

double Simulation::ball_wall_gap(int wall) const {
  if (wall == kWallBaseMinus) return (bx_[0] + H_) - Rb_;
  if (wall == kWallBasePlus) return (H_ - bx_[0]) - Rb_;
  return R_ - std::hypot(bx_[1], bx_[2]) - Rb_;
}

double Simulation::ball_wall_normal_speed(int wall) const {
  if (wall == kWallBaseMinus) return -bv_[0];
  if (wall == kWallBasePlus) return bv_[0];
  const double rho = std::hypot(bx_[1], bx_[2]);
  return rho > 0 ? (bx_[1] * bv_[1] + bx_[2] * bv_[2]) / rho : 0.0;
}

std::size_t Simulation::neighbour_pairs() const {
  std::size_t s = 0;
  for (int c : nbr_count_) s += c;
  return s / 2;
}

namespace {

// One body's state, by reference into the engine's arrays (a particle's entries or the ball's).
struct BodyRef {
  double &x, &y, &z;           // [m] position, vial frame
  double &vx, &vy, &vz;        // [m/s] velocity
  const double &ax, &ay, &az;  // [m/s^2] acceleration of the last force evaluation
};

// The walls as one body sees them.
struct WallGeometry {
  double H, R;      // [m] vial half length and radius
  double radius;    // [m] body radius
  const WallLaw& law;  // its exact spring-dashpot flow (Eq. 1)
  bool exact;       // exact wall scheme (else velocity Verlet)
};

// Kick and drift of one body over a step (velocity Verlet's first half kick, then the drift).
// Away from the walls: v += dt/2 a, x += dt v. With the exact wall scheme, a body that is in or may
// reach contact with a base or the lateral surface during the step has that wall's normal coordinate
// advanced by the exact forced spring-dashpot flow (wall_flow, Eq. 1) under the normal component of its
// other forces at the start of the step, f(n); the other directions are kicked and drift as usual. The
// closing half kick along that normal is then h (f(n+1) - f(n)), which makes the impulse of the other
// forces the trapezoid dt (f(n) + f(n+1)) / 2, as velocity Verlet has it (second order).
// Returns bit 0 / bit 1 when the base / lateral flow was used, stores f(n) in f_normal[0] / f_normal[1]
// (x and outward radial components [m/s^2]), and adds the energy dissipated [J] to `dissipated`.
inline int kick_drift_body(const BodyRef& b, const WallGeometry& w, double dt, double& dissipated, double* f_normal) {
  const double h = 0.5 * dt;
  const double kx = b.vx + h * b.ax, ky = b.vy + h * b.ay, kz = b.vz + h * b.az;  // v(n+1/2) [m/s]
  const double xn = b.x + dt * kx, yn = b.y + dt * ky, zn = b.z + dt * kz;        // x(n+1) [m]
  const double lim = w.H - w.radius, lr = w.R - w.radius;
  const bool in_base = w.exact && (std::abs(xn) > lim || std::abs(b.x) > lim);
  const bool in_lat = w.exact && (yn * yn + zn * zn > lr * lr || b.y * b.y + b.z * b.z > lr * lr);
  int flags = 0;
  if (in_base) {
    const double sg = b.x >= 0.0 ? 1.0 : -1.0;  // nearer base
    double s = (w.H - sg * b.x) - w.radius, v = -sg * b.vx;  // surface gap [m] and its rate [m/s]
    dissipated += wall_flow(w.law, dt, s, v, -sg * b.ax);
    b.x = sg * (w.H - w.radius - s);
    b.vx = -sg * v;
    f_normal[0] = b.ax;
    flags |= 1;
  } else {
    b.x = xn;
    b.vx = kx;
  }
  if (in_lat) {
    const double rho = std::sqrt(b.y * b.y + b.z * b.z);
    const double ny = b.y / rho, nz = b.z / rho;  // outward radial unit vector
    const double vr = b.vy * ny + b.vz * nz, ar = b.ay * ny + b.az * nz;
    const double vty = b.vy - vr * ny + h * (b.ay - ar * ny), vtz = b.vz - vr * nz + h * (b.az - ar * nz);
    double s = (w.R - rho) - w.radius, v = -vr;
    dissipated += wall_flow(w.law, dt, s, v, -ar);
    const double py = b.y + dt * vty, pz = b.z + dt * vtz;  // tangential motion
    const double rho_t = std::sqrt(py * py + pz * pz), rho_new = w.R - w.radius - s;
    b.y = py / rho_t * rho_new;
    b.z = pz / rho_t * rho_new;
    b.vy = vty - v * ny;
    b.vz = vtz - v * nz;
    f_normal[1] = ar;
    flags |= 2;
  } else {
    b.y = yn;
    b.z = zn;
    b.vy = ky;
    b.vz = kz;
  }
  return flags;
}

// Closing half kick; along the normal of an exact wall flow it adds h (f(n+1) - f(n)).
inline void kick_body(const BodyRef& b, int flags, const double* f_normal, double h) {
  b.vx += (flags & 1) ? h * (b.ax - f_normal[0]) : h * b.ax;
  if (flags & 2) {
    const double rho = std::sqrt(b.y * b.y + b.z * b.z);
    const double ny = b.y / rho, nz = b.z / rho;
    b.vy += h * (b.ay - f_normal[1] * ny);  // = tangential h a + normal h (a_r(n+1) - f(n))
    b.vz += h * (b.az - f_normal[1] * nz);
  } else {
    b.vy += h * b.ay;
    b.vz += h * b.az;
  }
}

}  // namespace

Simulation::DriftBlock Simulation::kick_drift_block(int b) {
  const bool energy = opt_.energy_balance;
  const WallGeometry walls{H_, R_, r_, pw_law_, exact_pw_};
  const int i0 = b * kBlock, i1 = std::min(n_, i0 + kBlock);
  double diss = 0, w_old = 0, d_old = 0;
  DriftBlock out;
  for (int i = i0; i < i1; ++i) {
    const double xo = x_[i], yo = y_[i], zo = z_[i];
    const BodyRef body{x_[i], y_[i], z_[i], vx_[i], vy_[i], vz_[i], ax_[i], ay_[i], az_[i]};
    wall_flags_[i] = static_cast<char>(kick_drift_body(body, walls, dt_, diss, &flow_f_[2 * i]));
    const double xn = x_[i], yn = y_[i], zn = z_[i];
    if (energy) {
      const double dx = xn - xo, dy = yn - yo, dz = zn - zo;  // [m] this step's displacement
      dxs_[i] = dx;
      dys_[i] = dy;
      dzs_[i] = dz;
      w_old += efx_[i] * dx + efy_[i] * dy + efz_[i] * dz;
      d_old -= edx_[i] * dx + edy_[i] * dy + edz_[i] * dz;
    }
    const double ex = xn - xb_[i], ey = yn - yb_[i], ez = zn - zb_[i];  // [m] since the last build
    const double d2 = ex * ex + ey * ey + ez * ez;
    if (!(d2 <= 1e300)) out.non_finite = true;  // NaN or inf
    out.skin.add(d2);
  }
  out.exact_dissipated_j = diss;
  out.work_old_j = 0.5 * m_ * w_old;
  out.dissipated_old_j = 0.5 * m_ * d_old;
  return out;
}

void Simulation::kick_drift() {
  for_each_index(blocks_, parallel_, [&](int b) { drift_blocks_[b] = kick_drift_block(b); });
  // ball (one body, serial)
  const double bo[3] = {bx_[0], bx_[1], bx_[2]};
  double diss = 0;
  const BodyRef ball{bx_[0], bx_[1], bx_[2], bv_[0], bv_[1], bv_[2], ba_[0], ba_[1], ba_[2]};
  ball_flags_ = kick_drift_body(ball, WallGeometry{H_, R_, Rb_, bw_law_, exact_bw_}, dt_, diss, ball_flow_f_);
  double exact_diss = diss, w_old = 0, d_old = 0;
  bool bad = false;
  SkinMonitor skin;
  for (const DriftBlock& blk : drift_blocks_) {  // block order
    exact_diss += blk.exact_dissipated_j;
    w_old += blk.work_old_j;
    d_old += blk.dissipated_old_j;
    skin.merge(blk.skin);
    bad |= blk.non_finite;
  }
  if (opt_.energy_balance) {
    for (int c = 0; c < 3; ++c) ball_dx_[c] = bx_[c] - bo[c];
    w_old += 0.5 * M_ * (ball_ef_[0] * ball_dx_[0] + ball_ef_[1] * ball_dx_[1] + ball_ef_[2] * ball_dx_[2]);
    d_old -= 0.5 * M_ * (ball_ed_[0] * ball_dx_[0] + ball_ed_[1] * ball_dx_[1] + ball_ed_[2] * ball_dx_[2]);
  }
  step_exact_dissipation_ = exact_diss;
  step_work_old_ = w_old;
  step_diss_old_ = d_old;
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(bx_[c]) || !std::isfinite(bv_[c])) bad = true;
  if (bad) check_finite_at(step_ + 1);
  // Neighbour decision (the ball is not in the list: its contacts are checked against every particle).
  if (skin.exceeded(skin_)) rebuild_forced_ = true;
}

void Simulation::check_finite_at(long step) {
  auto fail = [&](int body, const char* q, double v) {
    std::ostringstream o;
    o << "state became non-finite at step " << step << " (t = " << fmt(step * dt_) << " s): "
      << (body < 0 ? std::string("ball") : "particle " + std::to_string(body)) << " " << q << " = " << v;
    throw NonFiniteError(o.str(), step, body);
  };
  const char* names[6] = {"x [m]", "y [m]", "z [m]", "vx [m/s]", "vy [m/s]", "vz [m/s]"};
  for (int c = 0; c < 3; ++c) {
    if (!std::isfinite(bx_[c])) fail(-1, names[c], bx_[c]);
    if (!std::isfinite(bv_[c])) fail(-1, names[3 + c], bv_[c]);
  }
  for (int id = 0; id < n_; ++id) {
    const int i = index_of_[id];
    const double q[6] = {x_[i], y_[i], z_[i], vx_[i], vy_[i], vz_[i]};
    for (int c = 0; c < 6; ++c)
      if (!std::isfinite(q[c])) fail(id, names[c], q[c]);
  }
}

void Simulation::reorder_spatially() {
  // New order: the cell order of the last build, so that bodies near in space are near in memory and
  // each thread's contiguous share of the loops is a compact region of the vial.
  const std::vector<int>& sorted = grid_.order();
  std::vector<double> tmp(n_);
  auto permute = [&](std::vector<double>& v) {
    if (v.size() != static_cast<std::size_t>(n_)) return;
    for (int k = 0; k < n_; ++k) tmp[k] = v[sorted[k]];
    v.swap(tmp);
  };
  for (auto* v : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &ax_, &ay_, &az_, &efx_, &efy_, &efz_, &edx_, &edy_, &edz_, &dxs_,
                  &dys_, &dzs_})
    permute(*v);
  std::vector<double> f2(2 * static_cast<std::size_t>(n_));
  std::vector<long> contact(n_);
  std::vector<char> flags(n_);
  std::vector<int> ids(n_);
  for (int k = 0; k < n_; ++k) {
    const int o = sorted[k];
    f2[2 * k] = flow_f_[2 * o];
    f2[2 * k + 1] = flow_f_[2 * o + 1];
    contact[k] = ball_contact_step_[o];
    flags[k] = wall_flags_[o];
    ids[k] = id_[o];
  }
  flow_f_.swap(f2);
  ball_contact_step_.swap(contact);
  wall_flags_.swap(flags);
  id_.swap(ids);
  for (int k = 0; k < n_; ++k) index_of_[id_[k]] = k;
}

void Simulation::build_neighbours() {
  // Every kReorderEvery-th build first puts the bodies in the cell order of the previous build.
  if (builds_ > 0 && builds_ % kReorderEvery == 0) reorder_spatially();
  ++builds_;
  rebuild_forced_ = false;
  // Cells of twice the list cutoff: the neighbours of a body lie in the 2x2x2 cells of its octant.
  for_each_index(n_, parallel_, [&](int i) {
    const CellGrid::Place p = grid_.place(x_[i], y_[i], z_[i]);
    cell_of_[i] = p.cell;
    octant_[i] = p.octant;
  });
  grid_.sort(cell_of_);  // ascending index within a cell
  fill_neighbour_lists();
  std::copy(x_.begin(), x_.end(), xb_.begin());  // the skin test's reference positions
  std::copy(y_.begin(), y_.end(), yb_.begin());
  std::copy(z_.begin(), z_.end(), zb_.begin());
}

void Simulation::fill_neighbour_lists() {
  // Full lists (each pair from both sides): every body within the cutoff [m], in cell order. The
  // candidates are read from a copy of the positions in cell order (contiguous per cell row).
  const double cut2 = cutoff_ * cutoff_;  // [m^2]
  const std::vector<int>& order = grid_.order();
  const int placed = static_cast<int>(order.size());
  sorted_xyz_.resize(3 * static_cast<std::size_t>(placed));
  for_each_index(placed, parallel_, [&](int k) {
    const int j = order[k];
    sorted_xyz_[3 * k] = x_[j];
    sorted_xyz_[3 * k + 1] = y_[j];
    sorted_xyz_[3 * k + 2] = z_[j];
  });
  const double* sp = sorted_xyz_.data();
  for (;;) {
    if (nbr_.size() < static_cast<std::size_t>(n_) * nbr_cap_) nbr_.resize(static_cast<std::size_t>(n_) * nbr_cap_);
    const int cap = nbr_cap_;
    for_each_index(n_, parallel_, [&](int i) {
      int cnt = 0;
      int* out = &nbr_[static_cast<std::size_t>(i) * cap];
      const double xi = x_[i], yi = y_[i], zi = z_[i];
      grid_.for_each_range_in_octant(octant_[i], [&](int k0, int k1) {
        for (int k = k0; k < k1; ++k) {
          const double ex = xi - sp[3 * k], ey = yi - sp[3 * k + 1], ez = zi - sp[3 * k + 2];
          const int j = order[k];
          if (cnt < cap) out[cnt] = j;  // kept only if it counts (no branch on the distance)
          cnt += static_cast<int>((ex * ex + ey * ey + ez * ez < cut2) & (j != i));
        }
      });
      nbr_count_[i] = cnt;  // may exceed the capacity: then the list is rebuilt larger
    });
    const int overflow = n_ > 0 ? *std::max_element(nbr_count_.begin(), nbr_count_.end()) : 0;
    if (overflow <= cap) break;
    nbr_cap_ = std::max(2 * nbr_cap_, overflow + 16);  // grow and rebuild (deterministic)
  }
  // Packed (each body's list after the one before, same order): the force pass reads the few entries
  // of a body from consecutive memory, not one strided block per body.
  nbr_start_.resize(static_cast<std::size_t>(n_) + 1);
  nbr_start_[0] = 0;
  for (int i = 0; i < n_; ++i) nbr_start_[i + 1] = nbr_start_[i] + nbr_count_[i];
  nbr_packed_.resize(static_cast<std::size_t>(nbr_start_[n_]));
  for_each_index(n_, parallel_, [&](int i) {
    std::copy_n(nbr_.data() + static_cast<std::size_t>(i) * nbr_cap_, nbr_count_[i], nbr_packed_.data() + nbr_start_[i]);
  });
}

namespace {

// Position [m] and velocity [m/s] of one body (values).
struct BodyValues {
  double x, y, z, vx, vy, vz;
};

// The walls of the explicit contact law (Eq. 1) for one body class.
struct ExplicitWall {
  double H, R, radius;  // [m] vial half length, vial radius, body radius
  double kappa;         // [kg/s^2]
  double gamma;         // [kg/s]
  bool no_attraction;
};

// Wall contacts of one body (signed distances to the nearer base and to the lateral surface). With
// `apply`, adds the explicit spring-dashpot force to f and its dashpot part to g (when Energy); in any
// case adds the spring energy kappa delta^2 / 2 [J] to u (when Energy). Returns the largest wall overlap [m].
template <bool Energy>
inline double wall_contacts(const BodyValues& b, const ExplicitWall& w, bool apply, double f[3], double g[3],
                            double& u) {
  double overlap = 0;
  const double sx = w.H - std::abs(b.x) - w.radius;  // gap to the nearer base [m]
  if (sx < 0.0) {
    const double delta = -sx;
    overlap = delta;
    if (apply) {
      const double sg = b.x >= 0 ? 1.0 : -1.0;
      const double fn = normal_force(w.kappa, w.gamma, delta, sg * b.vx, w.no_attraction);  // Eq. (1) [N]
      f[0] -= sg * fn;
      if constexpr (Energy) g[0] -= sg * (fn - w.kappa * delta);
    }
    if constexpr (Energy) u += 0.5 * w.kappa * delta * delta;
  }
  const double rho2 = b.y * b.y + b.z * b.z, lr = w.R - w.radius;
  if (rho2 > lr * lr) {
    const double rho = std::sqrt(rho2);
    const double delta = rho - lr;  // lateral overlap [m]
    overlap = std::max(overlap, delta);
    if (apply) {
      const double ny = b.y / rho, nz = b.z / rho;  // outward
      const double fn = normal_force(w.kappa, w.gamma, delta, b.vy * ny + b.vz * nz, w.no_attraction);  // Eq. (1)
      f[1] -= fn * ny;
      f[2] -= fn * nz;
      if constexpr (Energy) {
        g[1] -= (fn - w.kappa * delta) * ny;
        g[2] -= (fn - w.kappa * delta) * nz;
      }
    }
    if constexpr (Energy) u += 0.5 * w.kappa * delta * delta;
  }
  return overlap;
}

// Fictitious acceleration [m/s^2] of a body at rho = (x, y, z) moving at v in the vial frame (docs/model.md
// "Vial motion"): m dv/dt = F - m[Omega_dot x rho + Omega x (Omega x rho) + 2 Omega x v] (+ m g), evaluated as
// the affine map a_f = c + A rho + B v of the step (B has a zero diagonal).
struct Accel {
  double x, y, z;
};
inline Accel fictitious_accel(const FictitiousMap& F, const BodyValues& b) {
  return {F.c[0] + F.A[0][0] * b.x + F.A[0][1] * b.y + F.A[0][2] * b.z + F.B[0][1] * b.vy + F.B[0][2] * b.vz,
          F.c[1] + F.A[1][0] * b.x + F.A[1][1] * b.y + F.A[1][2] * b.z + F.B[1][0] * b.vx + F.B[1][2] * b.vz,
          F.c[2] + F.A[2][0] * b.x + F.A[2][1] * b.y + F.A[2][2] * b.z + F.B[2][0] * b.vx + F.B[2][1] * b.vy};
}

}  // namespace

// One particle's contact force [N] and its dashpot part [N] (the latter for the energy balance only).
struct Simulation::ContactForce {
  double fx = 0, fy = 0, fz = 0;
  double gx = 0, gy = 0, gz = 0;
};

template <bool Energy>
void Simulation::particle_particle_contacts(int i, ContactForce& f, double& spring_j, double& max_overlap_m) const {
  // Eq. (1) for every listed neighbour in contact, gathered from the full list in its fixed order:
  // N = kappa delta + gamma d(delta)/dt along the unit vector from j to i.
  const double d_pp = 2.0 * r_, d_pp2 = d_pp * d_pp;  // contact distance [m], [m^2]
  const double kpp = pp_.kappa_kg_s2, gpp = pp_.gamma_kg_s;
  const double xi = x_[i], yi = y_[i], zi = z_[i];
  const double vxi = vx_[i], vyi = vy_[i], vzi = vz_[i];
  const int* nb = nbr_packed_.data() + nbr_start_[i];  // (the packed lists may be empty: no operator[])
  const int cnt = nbr_start_[i + 1] - nbr_start_[i];
  for (int k = 0; k < cnt; ++k) {
    const int j = nb[k];
    const double ex = xi - x_[j], ey = yi - y_[j], ez = zi - z_[j];
    const double d2 = ex * ex + ey * ey + ez * ez;
    if (d2 >= d_pp2) continue;
    const double d = std::sqrt(d2);
    const double inv_d = d > 0 ? 1.0 / d : 0.0;
    const double nx = ex * inv_d, ny = ey * inv_d, nz = ez * inv_d;
    const double delta = d_pp - d;                                                          // overlap [m]
    const double ddot = -((vxi - vx_[j]) * nx + (vyi - vy_[j]) * ny + (vzi - vz_[j]) * nz);  // [m/s]
    const double fn = normal_force(kpp, gpp, delta, ddot, no_attraction_);                   // Eq. (1) [N]
    f.fx += fn * nx;
    f.fy += fn * ny;
    f.fz += fn * nz;
    max_overlap_m = std::max(max_overlap_m, delta);
    if constexpr (Energy) {
      const double fd = fn - kpp * delta;  // dashpot part (after clipping)
      f.gx += fd * nx;
      f.gy += fd * ny;
      f.gz += fd * nz;
      spring_j += 0.25 * kpp * delta * delta;  // each pair is visited from both sides
    }
  }
}

template <bool Energy>
void Simulation::particle_ball_contact(int i, ContactForce& f, ForceBlock& acc, double& max_overlap_m) {
  // Eq. (1) between particle i and the ball; the ball takes the reaction.
  const double d_pb = r_ + Rb_, d_pb2 = d_pb * d_pb;  // contact distance [m], [m^2]
  const double kpb = pb_.kappa_kg_s2, gpb = pb_.gamma_kg_s;
  const double ex = x_[i] - bx_[0], ey = y_[i] - bx_[1], ez = z_[i] - bx_[2];
  const double d2 = ex * ex + ey * ey + ez * ez;
  if (!(d2 < d_pb2)) return;  // no contact (as written, a NaN distance is no contact either)
  const double d = std::sqrt(d2);
  const double inv_d = d > 0 ? 1.0 / d : 0.0;
  const double nx = ex * inv_d, ny = ey * inv_d, nz = ez * inv_d;
  const double delta = d_pb - d;  // overlap [m]
  const double ddot = -((vx_[i] - bv_[0]) * nx + (vy_[i] - bv_[1]) * ny + (vz_[i] - bv_[2]) * nz);  // [m/s]
  const double fn = normal_force(kpb, gpb, delta, ddot, no_attraction_);  // Eq. (1) [N]
  f.fx += fn * nx;
  f.fy += fn * ny;
  f.fz += fn * nz;
  acc.ball_force_n[0] -= fn * nx;  // reaction on the ball
  acc.ball_force_n[1] -= fn * ny;
  acc.ball_force_n[2] -= fn * nz;
  max_overlap_m = std::max(max_overlap_m, delta);
  if (opt_.track_ball_contacts) ball_contact_step_[i] = step_;
  if constexpr (Energy) {
    const double fd = fn - kpb * delta;
    f.gx += fd * nx;
    f.gy += fd * ny;
    f.gz += fd * nz;
    acc.spring_j += 0.5 * kpb * delta * delta;
    acc.ball_dashpot_n[0] -= fd * nx;
    acc.ball_dashpot_n[1] -= fd * ny;
    acc.ball_dashpot_n[2] -= fd * nz;
  }
}

template <bool Energy, bool ExplicitWalls>
void Simulation::powder_forces_block(int b, const FictitiousMap& F) {
  const int i0 = b * kBlock, i1 = std::min(n_, i0 + kBlock);
  const double inv_m = 1.0 / m_;  // [1/kg]
  const ExplicitWall walls{H_, R_, r_, pw_.kappa_kg_s2, pw_.gamma_kg_s, no_attraction_};
  ForceBlock acc;
  BlockMaxOverlap mo;
  double w_new = 0, d_new = 0;  // [m^2/s^2] per unit particle mass, scaled below
  for (int i = i0; i < i1; ++i) {
    const BodyValues body{x_[i], y_[i], z_[i], vx_[i], vy_[i], vz_[i]};
    // docs/model.md: a_f = -[Omega_dot x rho + Omega x (Omega x rho) + 2 Omega x v] [m/s^2]
    const Accel af = fictitious_accel(F, body);
    ContactForce f;
    particle_particle_contacts<Energy>(i, f, acc.spring_j, mo.particle_particle_m);
    particle_ball_contact<Energy>(i, f, acc, mo.particle_ball_m);
    {  // particle-wall contacts, Eq. (1) (signed distance: a body past the wall is still pushed back)
      double fw[3] = {0, 0, 0}, gw[3] = {0, 0, 0};
      const double overlap = wall_contacts<Energy>(body, walls, ExplicitWalls, fw, gw, acc.spring_j);
      mo.particle_wall_m = std::max(mo.particle_wall_m, overlap);
      f.fx += fw[0], f.fy += fw[1], f.fz += fw[2];
      if constexpr (Energy) f.gx += gw[0], f.gy += gw[1], f.gz += gw[2];
    }
    ax_[i] = af.x + f.fx * inv_m;  // m dv/dt = F - m [fictitious terms]
    ay_[i] = af.y + f.fy * inv_m;
    az_[i] = af.z + f.fz * inv_m;
    if constexpr (Energy) {
      efx_[i] = af.x;
      efy_[i] = af.y;
      efz_[i] = af.z;
      edx_[i] = f.gx * inv_m;
      edy_[i] = f.gy * inv_m;
      edz_[i] = f.gz * inv_m;
      w_new += af.x * dxs_[i] + af.y * dys_[i] + af.z * dzs_[i];
      d_new -= f.gx * inv_m * dxs_[i] + f.gy * inv_m * dys_[i] + f.gz * inv_m * dzs_[i];
    }
  }
  acc.work_new_j = 0.5 * m_ * w_new;  // trapezoid: (F(n) + F(n+1))/2 . dx, second half
  acc.dissipated_new_j = 0.5 * m_ * d_new;
  force_blocks_[b] = acc;
  overlap_blocks_[b] = mo;
}

template <bool Energy>
void Simulation::ball_forces(const VialFrameState& vs) {
  // Reaction of the powder and the powder's energy terms, summed in fixed block order.
  double fb[3] = {0, 0, 0}, g[3] = {0, 0, 0}, w_new = 0, d_new = 0, u = 0;  // [N], [N], [J], [J], [J]
  BlockMaxOverlap mo;
  for (int b = 0; b < blocks_; ++b) {
    const ForceBlock& blk = force_blocks_[b];
    for (int c = 0; c < 3; ++c) fb[c] += blk.ball_force_n[c];
    for (int c = 0; c < 3; ++c) g[c] += blk.ball_dashpot_n[c];
    w_new += blk.work_new_j;
    d_new += blk.dissipated_new_j;
    u += blk.spring_j;
    mo.particle_particle_m = std::max(mo.particle_particle_m, overlap_blocks_[b].particle_particle_m);
    mo.particle_ball_m = std::max(mo.particle_ball_m, overlap_blocks_[b].particle_ball_m);
    mo.particle_wall_m = std::max(mo.particle_wall_m, overlap_blocks_[b].particle_wall_m);
  }
  // Fictitious force on the ball (docs/model.md) and its wall contacts, Eq. (1).
  const Eigen::Vector3d af =
      fictitious_acceleration(motion_, vs, Eigen::Vector3d(bx_[0], bx_[1], bx_[2]), Eigen::Vector3d(bv_[0], bv_[1], bv_[2]));
  const BodyValues ball{bx_[0], bx_[1], bx_[2], bv_[0], bv_[1], bv_[2]};
  const ExplicitWall walls{H_, R_, Rb_, bw_.kappa_kg_s2, bw_.gamma_kg_s, no_attraction_};
  const double mo_bw = wall_contacts<Energy>(ball, walls, !exact_bw_, fb, g, u);
  for (int c = 0; c < 3; ++c) ba_[c] = af(c) + fb[c] / M_;  // m dv/dt = F - m [fictitious terms]
  if constexpr (Energy) {
    // Trapezoid line integrals along the step's displacement: (F(n) + F(n+1))/2 . dx.
    for (int c = 0; c < 3; ++c) {
      ball_ef_[c] = af(c);
      ball_ed_[c] = g[c] / M_;
    }
    w_new += 0.5 * M_ * (af(0) * ball_dx_[0] + af(1) * ball_dx_[1] + af(2) * ball_dx_[2]);
    d_new -= 0.5 * (g[0] * ball_dx_[0] + g[1] * ball_dx_[1] + g[2] * ball_dx_[2]);
    energy_.spring_j = u;
    energy_.work_fictitious_j += step_work_old_ + w_new;
    energy_.dissipated_j += step_diss_old_ + d_new + step_exact_dissipation_;
    step_work_old_ = step_diss_old_ = step_exact_dissipation_ = 0;
  }
  // Overlap ratios: overlap / diameter of the smaller body.
  auto record = [&](PairClass c, double overlap_m, double d_m) {
    max_overlap_[int(c)] = std::max(max_overlap_[int(c)], overlap_m / d_m);
  };
  record(PairClass::ParticleParticle, mo.particle_particle_m, 2 * r_);
  record(PairClass::ParticleBall, mo.particle_ball_m, 2 * r_);
  record(PairClass::ParticleWall, mo.particle_wall_m, 2 * r_);
  record(PairClass::BallWall, mo_bw, 2 * Rb_);
}

template <bool Energy, bool ExplicitWalls>
void Simulation::compute_forces_impl() {
  const VialFrameState vs = vial_frame_state(motion_, time_s());
  const FictitiousMap F = fictitious_map(motion_, vs);
  for_each_index(blocks_, parallel_, [&](int b) { powder_forces_block<Energy, ExplicitWalls>(b, F); });
  ball_forces<Energy>(vs);
}

void Simulation::compute_forces() {
  const bool e = opt_.energy_balance, ex = !exact_pw_;
  if (e && ex) compute_forces_impl<true, true>();
  else if (e) compute_forces_impl<true, false>();
  else if (ex) compute_forces_impl<false, true>();
  else compute_forces_impl<false, false>();
}

void Simulation::kick() {
  const double h = 0.5 * dt_;
  for_each_index(n_, parallel_, [&](int i) {
    kick_body(BodyRef{x_[i], y_[i], z_[i], vx_[i], vy_[i], vz_[i], ax_[i], ay_[i], az_[i]}, wall_flags_[i],
              &flow_f_[2 * i], h);
  });
  kick_body(BodyRef{bx_[0], bx_[1], bx_[2], bv_[0], bv_[1], bv_[2], ba_[0], ba_[1], ba_[2]}, ball_flags_, ball_flow_f_,
            h);
}

void Simulation::update_energy_after_kick() {
  for_each_index(blocks_, parallel_, [&](int b) {
    const int i0 = b * kBlock, i1 = std::min(n_, i0 + kBlock);
    double v2 = 0;  // [m^2/s^2]
    for (int i = i0; i < i1; ++i) v2 += vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i];
    kinetic_blocks_[b] = v2;
  });
  double v2 = 0;
  for (int b = 0; b < blocks_; ++b) v2 += kinetic_blocks_[b];
  energy_.kinetic_j = 0.5 * m_ * v2 + ball_kinetic_energy_j();
  energy_.max_abs_residual_j = std::max(energy_.max_abs_residual_j, std::abs(energy_.residual_j()));
}

void Simulation::step() {
  kick_drift();                         // v(n+1/2), x(n+1)
  ++step_;
  if (rebuild_forced_) build_neighbours();  // neighbour decision (set by the drift's displacements)
  compute_forces();                     // a(n+1) from x(n+1), v(n+1/2)
  kick();                               // v(n+1)
  if (opt_.energy_balance) update_energy_after_kick();
}

std::vector<double> Simulation::save_state() const {
  // Everything that determines the future bit for bit: state arrays in the engine's internal order,
  // that order itself, the neighbour-build count (it schedules the reorders), and the accumulators.
  std::vector<double> s;
  s.reserve(static_cast<std::size_t>(n_) * 22 + 64);
  s.push_back(static_cast<double>(builds_));
  for (int i = 0; i < n_; ++i) s.push_back(static_cast<double>(id_[i]));
  for (int i = 0; i < n_; ++i) s.push_back(static_cast<double>(ball_contact_step_[i]));
  for (auto* v : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &ax_, &ay_, &az_, &xb_, &yb_, &zb_}) s.insert(s.end(), v->begin(), v->end());
  for (int c = 0; c < 3; ++c) s.push_back(bx_[c]);
  for (int c = 0; c < 3; ++c) s.push_back(bv_[c]);
  for (int c = 0; c < 3; ++c) s.push_back(ba_[c]);
  for (int c = 0; c < kPairClassCount; ++c) s.push_back(max_overlap_[c]);
  if (opt_.energy_balance) {
    for (auto* v : {&efx_, &efy_, &efz_, &edx_, &edy_, &edz_}) s.insert(s.end(), v->begin(), v->end());
    for (int c = 0; c < 3; ++c) s.push_back(ball_ef_[c]);
    for (int c = 0; c < 3; ++c) s.push_back(ball_ed_[c]);
    for (double e : {energy_.kinetic_j, energy_.spring_j, energy_.work_fictitious_j, energy_.dissipated_j,
                     energy_.e0_j, energy_.max_abs_residual_j})
      s.push_back(e);
  }
  return s;
}

namespace {
// A step index recorded at step `saved` of one dt, at the same time counted at step `now` of another:
// -1 stays -1 (never), "at the saved step" stays "now", an earlier one stays earlier.
long rebase_step(long v, long saved, long now) {
  if (v < 0 || saved == now) return v;
  if (v == saved) return now;
  return std::min(now - 1, std::lround(static_cast<double>(v) * static_cast<double>(now) / static_cast<double>(saved)));
}
}  // namespace

void Simulation::load_state(long step, const std::vector<double>& s, long saved_step) {
  if (saved_step < 0) saved_step = step;
  const std::size_t expect = 1 + static_cast<std::size_t>(n_) * 14 + 9 + kPairClassCount +
                             (opt_.energy_balance ? static_cast<std::size_t>(n_) * 6 + 12 : 0);
  if (s.size() != expect)
    throw std::runtime_error("checkpoint state has " + std::to_string(s.size()) + " values, expected " +
                             std::to_string(expect));
  auto whole = [](double v, double lo, double hi, const char* what) {  // an integer field stored as a double
    if (!(v >= lo && v <= hi) || v != std::floor(v))
      throw std::runtime_error(std::string("checkpoint state: ") + what + " out of range");
    return static_cast<long>(v);
  };
  std::size_t k = 0;
  builds_ = whole(s[k++], 0, 9.0e15, "neighbour build count");
  std::vector<char> seen(static_cast<std::size_t>(n_), 0);
  for (int i = 0; i < n_; ++i) {
    const double v = s[k++];
    if (!(v >= 0 && v < n_) || seen[static_cast<std::size_t>(v)])
      throw std::runtime_error("checkpoint state: particle ids are not a permutation of 0.." + std::to_string(n_ - 1));
    id_[i] = static_cast<int>(v);
    seen[static_cast<std::size_t>(v)] = 1;
  }
  for (int i = 0; i < n_; ++i)
    ball_contact_step_[i] = rebase_step(whole(s[k++], -1, static_cast<double>(saved_step), "ball contact step"), saved_step, step);
  for (int i = 0; i < n_; ++i) index_of_[id_[i]] = i;
  for (auto* v : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &ax_, &ay_, &az_, &xb_, &yb_, &zb_})
    for (auto& e : *v) e = s[k++];
  for (int c = 0; c < 3; ++c) bx_[c] = s[k++];
  for (int c = 0; c < 3; ++c) bv_[c] = s[k++];
  for (int c = 0; c < 3; ++c) ba_[c] = s[k++];
  for (int c = 0; c < kPairClassCount; ++c) max_overlap_[c] = s[k++];
  if (opt_.energy_balance) {
    for (auto* v : {&efx_, &efy_, &efz_, &edx_, &edy_, &edz_})
      for (auto& e : *v) e = s[k++];
    for (int c = 0; c < 3; ++c) ball_ef_[c] = s[k++];
    for (int c = 0; c < 3; ++c) ball_ed_[c] = s[k++];
    for (double* e : {&energy_.kinetic_j, &energy_.spring_j, &energy_.work_fictitious_j, &energy_.dissipated_j,
                      &energy_.e0_j, &energy_.max_abs_residual_j})
      *e = s[k++];
  }
  for (const auto* v : {&xb_, &yb_, &zb_})
    for (double e : *v)
      if (!std::isfinite(e)) throw std::runtime_error("checkpoint state: a neighbour-build position is not finite");
  step_ = step;
  // Rebuild the neighbour list from the saved build positions, as the uninterrupted run has it (the
  // build count is restored afterwards so that the reorder schedule continues unchanged).
  std::vector<double> xs = x_, ys = y_, zs = z_;
  x_ = xb_;
  y_ = yb_;
  z_ = zb_;
  const long b = builds_;
  builds_ = 1;  // a build that does not reorder
  build_neighbours();
  builds_ = b;
  x_ = xs;
  y_ = ys;
  z_ = zs;
}

}  // namespace millviz
