#include "simulation.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <sstream>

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

VialMotionParams vial_motion_params(const Scene& s) {
  VialMotionParams p;
  p.frequency_hz = s.frequency_hz;
  p.theta0_rad = s.theta0_rad;
  p.alpha0_rad = s.alpha0_rad;
  p.arm_length_m = s.arm_length_m;
  p.phase_rad = s.phase_rad;
  p.k_alpha = s.k_alpha;
  p.gravity_inertial_m_s2 = Eigen::Vector3d(s.gravity_m_s2[0], s.gravity_m_s2[1], s.gravity_m_s2[2]);
  return p;
}

std::vector<ClassReport> stability_report(const Scene& s, bool numerical) {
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
    const bool no_attr = s.contact_end == ContactEnd::NoAttraction;
    if (numerical && r.stable) r.at_dt = numerical_collision(set.kappa_kg_s2, set.gamma_kg_s, m, s.dt_s, exact, no_attr, 8);
    out.push_back(r);
  }
  return out;
}

void require_stable(const Scene& s) {
  std::ostringstream msg;
  bool bad = false;
  for (const auto& r : stability_report(s, false)) {
    if (r.stable) continue;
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

Simulation::Simulation(const Scene& scene, const SimOptions& opt) : scene_(scene), opt_(opt) {
  require_stable(scene_);
  n_ = scene_.particle_count;
  dt_ = scene_.dt_s;
  motion_ = vial_motion_params(scene_);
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

  // Initial ordered array (README "Model", initial state): layers along x, each filling a disc.
  const double a = scene_.lattice_spacing_m;
  std::vector<std::pair<double, double>> layer;
  const int K = static_cast<int>(std::floor(scene_.block_radius_m / a + 1e-9));
  for (int j = -K; j <= K; ++j)
    for (int k = -K; k <= K; ++k) {
      const double yy = j * a, zz = k * a;
      if (yy * yy + zz * zz <= scene_.block_radius_m * scene_.block_radius_m * (1 + 1e-12)) layer.emplace_back(yy, zz);
    }
  if (n_ > 0 && layer.empty())
    throw SceneError(scene_.source + ": [initial] block_radius_m = " + fmt(scene_.block_radius_m) +
                     " holds no lattice point at lattice_spacing_m = " + fmt(a));
  x_.resize(n_);
  y_.resize(n_);
  z_.resize(n_);
  for (int i = 0; i < n_; ++i) {
    const int l = i / static_cast<int>(layer.size());
    const auto& p = layer[i % layer.size()];
    x_[i] = scene_.block_x_min_m + l * a;
    y_[i] = p.first;
    z_[i] = p.second;
  }
  if (n_ > 0) {
    const double xmax = x_[n_ - 1];
    if (scene_.block_x_min_m < -H_ + r_ - 1e-12 || xmax > H_ - r_ + 1e-12 ||
        scene_.block_radius_m > R_ - r_ + 1e-12)
      notes_.push_back("initial array touches or crosses a wall (x from " + fmt(scene_.block_x_min_m) + " to " +
                       fmt(xmax) + " m, disc radius " + fmt(scene_.block_radius_m) + " m)");
    if (a < scene_.particle_diameter_m)
      notes_.push_back("initial array overlaps: lattice_spacing_m = " + fmt(a) + " < particle diameter");
    if (xmax > H_ + r_ || scene_.block_radius_m > R_ + r_)
      throw SceneError(scene_.source + ": the initial array of " + std::to_string(n_) +
                       " particles does not fit the vial (last layer at x = " + fmt(xmax) + " m; bases at +-" +
                       fmt(H_) + " m); lower [charge] particle_count or [initial] lattice_spacing_m");
  }
  for (int c = 0; c < 3; ++c) bx_[c] = scene_.ball_position_m[c];
  {
    const double rho = std::hypot(bx_[1], bx_[2]);
    if (std::abs(bx_[0]) > H_ - Rb_ || rho > R_ - Rb_)
      throw SceneError(scene_.source + ": [initial] ball_position_m puts the ball outside the vial");
  }
  int ball_overlaps = 0;
  for (int i = 0; i < n_; ++i) {
    const double d = std::sqrt((x_[i] - bx_[0]) * (x_[i] - bx_[0]) + (y_[i] - bx_[1]) * (y_[i] - bx_[1]) +
                               (z_[i] - bx_[2]) * (z_[i] - bx_[2]));
    ball_overlaps += d < r_ + Rb_;
  }
  if (ball_overlaps > 0)
    notes_.push_back(std::to_string(ball_overlaps) + " particles start overlapping the ball");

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
  const int nblocks = (n_ + kBlock - 1) / kBlock;
  block_sums_.assign(std::max(nblocks, 1), {});
  block_max_.assign(std::max(nblocks, 1), {});
  if (opt_.energy_balance) {
    for (auto* v : {&efx_, &efy_, &efz_, &edx_, &edy_, &edz_, &dxs_, &dys_, &dzs_}) v->assign(n_, 0.0);
  }

  // Neighbour search: cells of the list cutoff on a spatial hash (see build_neighbours).
  skin_ = scene_.neighbour_skin_m;
  cutoff_ = 2.0 * r_ + skin_;
  cell_size_ = 2.0 * cutoff_;
  for (int d = 0; d < 3; ++d) {
    const double half = d == 0 ? H_ : R_;
    grid_lo_[d] = -half - cell_size_;
    grid_n_[d] = static_cast<int>(std::ceil(2 * (half + cell_size_) / cell_size_)) + 1;
  }
  const long ncells = static_cast<long>(grid_n_[0]) * grid_n_[1] * grid_n_[2];
  if (ncells > 50000000L)
    throw SceneError(scene_.source + ": neighbour grid of " + std::to_string(ncells) +
                     " cells is too large; raise [integration] neighbour_skin_m");
  cell_start_.assign(ncells + 2, 0);
  cell_fill_.assign(n_, 0);
  sorted_.assign(n_, 0);
  cell_of_.assign(n_, 0);
  octant_.assign(n_, 0);
  nbr_count_.assign(n_, 0);

  if (opt_.threads > 0) omp_set_num_threads(opt_.threads);
  build_neighbours();
  refresh();
}

Simulation::~Simulation() = default;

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

// Kick and drift of one body over a step (velocity Verlet's first half kick, then the drift).
// Away from the walls: v += dt/2 a, x += dt v. With the exact wall scheme, a body that is in or may
// reach contact with a base or the lateral surface during the step has that wall's normal coordinate
// advanced by the exact forced spring-dashpot flow (wall_flow) under the normal component of its other
// forces at the start of the step, f(n); the other directions are kicked and drift as usual. The
// closing half kick along that normal is then h (f(n+1) - f(n)), which makes the impulse of the other
// forces the trapezoid dt (f(n) + f(n+1)) / 2, as velocity Verlet has it (second order).
// Returns bit 0 / bit 1 when the base / lateral flow was used, stores f(n) in f_base / f_lat
// (x and outward radial components), and adds the energy dissipated.
inline int kick_drift_body(double& x, double& y, double& z, double& vx, double& vy, double& vz, double ax, double ay,
                           double az, bool exact, const WallLaw& law, double H, double R, double rad, double dt,
                           double& dissipated, double& f_base, double& f_lat) {
  const double h = 0.5 * dt;
  const double kx = vx + h * ax, ky = vy + h * ay, kz = vz + h * az;
  const double xn = x + dt * kx, yn = y + dt * ky, zn = z + dt * kz;
  const double lim = H - rad, lr = R - rad;
  const bool in_base = exact && (std::abs(xn) > lim || std::abs(x) > lim);
  const bool in_lat = exact && (yn * yn + zn * zn > lr * lr || y * y + z * z > lr * lr);
  int flags = 0;
  if (in_base) {
    const double sg = x >= 0.0 ? 1.0 : -1.0;  // nearer base
    double s = (H - sg * x) - rad, w = -sg * vx;  // surface gap [m] and its rate [m/s]
    dissipated += wall_flow(law, dt, s, w, -sg * ax);
    x = sg * (H - rad - s);
    vx = -sg * w;
    f_base = ax;
    flags |= 1;
  } else {
    x = xn;
    vx = kx;
  }
  if (in_lat) {
    const double rho = std::sqrt(y * y + z * z);
    const double ny = y / rho, nz = z / rho;  // outward radial unit vector
    const double vr = vy * ny + vz * nz, ar = ay * ny + az * nz;
    const double vty = vy - vr * ny + h * (ay - ar * ny), vtz = vz - vr * nz + h * (az - ar * nz);
    double s = (R - rho) - rad, w = -vr;
    dissipated += wall_flow(law, dt, s, w, -ar);
    const double py = y + dt * vty, pz = z + dt * vtz;  // tangential motion
    const double rho_t = std::sqrt(py * py + pz * pz), rho_new = R - rad - s;
    y = py / rho_t * rho_new;
    z = pz / rho_t * rho_new;
    vy = vty - w * ny;
    vz = vtz - w * nz;
    f_lat = ar;
    flags |= 2;
  } else {
    y = yn;
    z = zn;
    vy = ky;
    vz = kz;
  }
  return flags;
}

// Closing half kick; along the normal of an exact wall flow it adds h (f(n+1) - f(n)).
inline void kick_body(double y, double z, double& vx, double& vy, double& vz, double ax, double ay, double az,
                      int flags, double f_base, double f_lat, double h) {
  vx += (flags & 1) ? h * (ax - f_base) : h * ax;
  if (flags & 2) {
    const double rho = std::sqrt(y * y + z * z);
    const double ny = y / rho, nz = z / rho;
    vy += h * (ay - f_lat * ny);  // = tangential h a + normal h (a_r(n+1) - f(n))
    vz += h * (az - f_lat * nz);
  } else {
    vy += h * ay;
    vz += h * az;
  }
}

}  // namespace

void Simulation::kick_drift() {
  const int nblocks = static_cast<int>(block_sums_.size());
  const bool energy = opt_.energy_balance;
  const bool exact = exact_pw_;
  const double H = H_, R = R_, rad = r_, dt = dt_;
  for_each_index(nblocks, parallel_, [&](int b) {
    const int i0 = b * kBlock, i1 = std::min(n_, i0 + kBlock);
    double diss = 0, w_old = 0, d_old = 0, max_d2 = 0, second_d2 = 0;
    bool bad = false;
    for (int i = i0; i < i1; ++i) {
      const double xo = x_[i], yo = y_[i], zo = z_[i];
      wall_flags_[i] = static_cast<char>(kick_drift_body(x_[i], y_[i], z_[i], vx_[i], vy_[i], vz_[i], ax_[i], ay_[i],
                                                         az_[i], exact, pw_law_, H, R, rad, dt, diss, flow_f_[2 * i],
                                                         flow_f_[2 * i + 1]));
      const double xn = x_[i], yn = y_[i], zn = z_[i];
      if (energy) {
        const double dx = xn - xo, dy = yn - yo, dz = zn - zo;
        dxs_[i] = dx;
        dys_[i] = dy;
        dzs_[i] = dz;
        w_old += efx_[i] * dx + efy_[i] * dy + efz_[i] * dz;
        d_old -= edx_[i] * dx + edy_[i] * dy + edz_[i] * dz;
      }
      const double ex = xn - xb_[i], ey = yn - yb_[i], ez = zn - zb_[i];
      const double d2 = ex * ex + ey * ey + ez * ez;
      if (!(d2 <= 1e300)) bad = true;  // NaN or inf
      if (d2 > max_d2) {
        second_d2 = max_d2;
        max_d2 = d2;
      } else if (d2 > second_d2) {
        second_d2 = d2;
      }
    }
    block_sums_[b] = {diss, 0.5 * m_ * w_old, 0.5 * m_ * d_old, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    block_max_[b] = {max_d2, bad ? 1.0 : 0.0, second_d2, 0};
  });
  // ball (one body, serial)
  const double bo[3] = {bx_[0], bx_[1], bx_[2]};
  double diss = 0;
  ball_flags_ = kick_drift_body(bx_[0], bx_[1], bx_[2], bv_[0], bv_[1], bv_[2], ba_[0], ba_[1], ba_[2], exact_bw_,
                                bw_law_, H, R, Rb_, dt, diss, ball_flow_f_[0], ball_flow_f_[1]);
  double exact_diss = diss, w_old = 0, d_old = 0;
  bool bad = false;
  double d1 = 0, d2 = 0;  // the two largest squared displacements since the last build
  auto take = [&](double v) {
    if (v > d1) {
      d2 = d1;
      d1 = v;
    } else if (v > d2) {
      d2 = v;
    }
  };
  for (int b = 0; b < nblocks; ++b) {
    exact_diss += block_sums_[b][0];
    w_old += block_sums_[b][1];
    d_old += block_sums_[b][2];
    take(block_max_[b][0]);
    take(block_max_[b][2]);
    bad |= block_max_[b][1] != 0.0;
  }
  if (energy) {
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
  // Neighbour decision: a pair missing from the list can have come within the cutoff only if the two
  // bodies together moved more than the skin since the last build; the two largest displacements bound
  // that for every pair.
  if (std::sqrt(d1) + std::sqrt(d2) > skin_) rebuild_forced_ = true;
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
  // New order: the cell order of the last build (sorted_), so that bodies near in space are near in
  // memory and each thread's contiguous share of the loops is a compact region of the vial.
  std::vector<double> tmp(n_);
  auto permute = [&](std::vector<double>& v) {
    if (v.size() != static_cast<std::size_t>(n_)) return;
    for (int k = 0; k < n_; ++k) tmp[k] = v[sorted_[k]];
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
    const int o = sorted_[k];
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
  // Dense cell grid over the vial, cells of twice the list cutoff, filled by a counting sort (x
  // fastest). The neighbours of a body lie in the 2x2x2 cells of its octant, and the two cells along x
  // are adjacent in the sorted order: four contiguous ranges per body.
  const double inv = 1.0 / cell_size_;
  const int nx = grid_n_[0], ny = grid_n_[1], nz = grid_n_[2];
  auto cpos = [&](double v, double lo, int n) { return std::clamp((v - lo) * inv, 0.0, n - 1e-9); };
  for_each_index(n_, parallel_, [&](int i) {
    const double fx = cpos(x_[i], grid_lo_[0], nx), fy = cpos(y_[i], grid_lo_[1], ny), fz = cpos(z_[i], grid_lo_[2], nz);
    const int cx = static_cast<int>(fx), cy = static_cast<int>(fy), cz = static_cast<int>(fz);
    cell_of_[i] = (cz * ny + cy) * nx + cx;
    // lower neighbour cell in a direction when the body sits in the lower half of its cell
    const int ox = std::max(cx - (fx - cx < 0.5 ? 1 : 0), 0);
    const int oy = std::max(cy - (fy - cy < 0.5 ? 1 : 0), 0);
    const int oz = std::max(cz - (fz - cz < 0.5 ? 1 : 0), 0);
    octant_[i] = (oz * ny + oy) * nx + ox;
  });
  // counting sort by cell, ascending id within a cell
  std::fill(cell_start_.begin(), cell_start_.end(), 0);
  for (int i = 0; i < n_; ++i) cell_fill_[i] = cell_start_[cell_of_[i] + 1]++;  // rank within the cell
  const int ncell = nx * ny * nz;
  for (int c = 0; c <= ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  for (int i = 0; i < n_; ++i) sorted_[cell_start_[cell_of_[i]] + cell_fill_[i]] = i;
  const double cut2 = cutoff_ * cutoff_;
  for (;;) {
    if (nbr_.size() < static_cast<std::size_t>(n_) * nbr_cap_) nbr_.resize(static_cast<std::size_t>(n_) * nbr_cap_);
    const int cap = nbr_cap_;
    for_each_index(n_, parallel_, [&](int i) {
      const int c0 = octant_[i];
      int cnt = 0;
      int* out = &nbr_[static_cast<std::size_t>(i) * nbr_cap_];
      const double xi = x_[i], yi = y_[i], zi = z_[i];
      for (int dz = 0; dz <= 1; ++dz)
        for (int dy = 0; dy <= 1; ++dy) {
          const int c = c0 + (dz * ny + dy) * nx;
          if (c >= ncell) continue;  // a clamped body past the last row: nothing lies beyond
          for (int k = cell_start_[c], e = cell_start_[c + 2]; k < e; ++k) {  // cells c and c + 1 (x)
            const int j = sorted_[k];
            const double ex = xi - x_[j], ey = yi - y_[j], ez = zi - z_[j];
            if (ex * ex + ey * ey + ez * ez < cut2 && j != i) {
              if (cnt < nbr_cap_) out[cnt] = j;
              ++cnt;
            }
          }
        }
      nbr_count_[i] = cnt;  // may exceed the capacity: then the list is rebuilt larger
    });
    const int overflow = n_ > 0 ? *std::max_element(nbr_count_.begin(), nbr_count_.end()) : 0;
    if (overflow <= cap) break;
    nbr_cap_ = std::max(2 * nbr_cap_, overflow + 16);  // grow and rebuild (deterministic)
  }
  std::copy(x_.begin(), x_.end(), xb_.begin());
  std::copy(y_.begin(), y_.end(), yb_.begin());
  std::copy(z_.begin(), z_.end(), zb_.begin());
}

namespace {
// Wall contacts of one body (signed distances to the nearer base and to the lateral surface). With
// `apply`, adds the explicit spring-dashpot force (Eq. 1) to f and its dashpot part to g (when Energy);
// in any case adds the spring energy to u (when Energy). Returns the largest wall overlap [m].
template <bool Energy>
inline double wall_contacts(double x, double y, double z, double vx, double vy, double vz, double rad, double H,
                            double R, double kappa, double gamma, bool noatt, bool apply, double f[3], double g[3],
                            double& u) {
  double overlap = 0;
  const double sx = H - std::abs(x) - rad;  // gap to the nearer base
  if (sx < 0.0) {
    const double delta = -sx;
    overlap = delta;
    if (apply) {
      const double sg = x >= 0 ? 1.0 : -1.0;
      const double fn = normal_force(kappa, gamma, delta, sg * vx, noatt);
      f[0] -= sg * fn;
      if constexpr (Energy) g[0] -= sg * (fn - kappa * delta);
    }
    if constexpr (Energy) u += 0.5 * kappa * delta * delta;
  }
  const double rho2 = y * y + z * z, lr = R - rad;
  if (rho2 > lr * lr) {
    const double rho = std::sqrt(rho2);
    const double delta = rho - lr;
    overlap = std::max(overlap, delta);
    if (apply) {
      const double ny = y / rho, nz = z / rho;  // outward
      const double fn = normal_force(kappa, gamma, delta, vy * ny + vz * nz, noatt);
      f[1] -= fn * ny;
      f[2] -= fn * nz;
      if constexpr (Energy) {
        g[1] -= (fn - kappa * delta) * ny;
        g[2] -= (fn - kappa * delta) * nz;
      }
    }
    if constexpr (Energy) u += 0.5 * kappa * delta * delta;
  }
  return overlap;
}

}  // namespace

template <bool Energy, bool ExplicitWalls>
void Simulation::compute_forces_impl() {
  const double t = time_s();
  const VialFrameState vs = vial_frame_state(motion_, t);
  const FictitiousMap F = fictitious_map(motion_, vs);
  const int nblocks = static_cast<int>(block_sums_.size());
  const double d_pp = 2.0 * r_, d_pp2 = d_pp * d_pp;
  const double d_pb = r_ + Rb_, d_pb2 = d_pb * d_pb;
  const double inv_m = 1.0 / m_;
  const double kpp = pp_.kappa_kg_s2, gpp = pp_.gamma_kg_s;
  const double kpb = pb_.kappa_kg_s2, gpb = pb_.gamma_kg_s;
  const double kpw = pw_.kappa_kg_s2, gpw = pw_.gamma_kg_s;
  const bool noatt = no_attraction_;
  const double bxs = bx_[0], bys = bx_[1], bzs = bx_[2];
  const double bvx = bv_[0], bvy = bv_[1], bvz = bv_[2];
  const double H = H_, R = R_, rad = r_;
  const bool track = opt_.track_ball_contacts;
  const long step = step_;
  for_each_index(nblocks, parallel_, [&](int b) {
    const int i0 = b * kBlock, i1 = std::min(n_, i0 + kBlock);
    double fbx = 0, fby = 0, fbz = 0, w_new = 0, d_new = 0, u = 0;
    double gbx = 0, gby = 0, gbz = 0;  // dashpot part of the reaction on the ball [N]
    double mo_pp = 0, mo_pb = 0, mo_pw = 0;
    for (int i = i0; i < i1; ++i) {
      const double xi = x_[i], yi = y_[i], zi = z_[i];
      const double vxi = vx_[i], vyi = vy_[i], vzi = vz_[i];
      // Fictitious acceleration (README "Model"): -[Omega_dot x rho + Omega x (Omega x rho) + 2 Omega x v] + g.
      const double afx = F.c[0] + F.A[0][0] * xi + F.A[0][1] * yi + F.A[0][2] * zi + F.B[0][1] * vyi + F.B[0][2] * vzi;
      const double afy = F.c[1] + F.A[1][0] * xi + F.A[1][1] * yi + F.A[1][2] * zi + F.B[1][0] * vxi + F.B[1][2] * vzi;
      const double afz = F.c[2] + F.A[2][0] * xi + F.A[2][1] * yi + F.A[2][2] * zi + F.B[2][0] * vxi + F.B[2][1] * vyi;
      double fx = 0, fy = 0, fz = 0;     // contact force [N]
      double gx = 0, gy = 0, gz = 0;     // its dashpot part [N] (energy balance only)
      // Particle-particle contacts, Eq. (1), gathered from the full neighbour list.
      const int* nb = &nbr_[static_cast<std::size_t>(i) * nbr_cap_];
      const int cnt = nbr_count_[i];
      for (int k = 0; k < cnt; ++k) {
        const int j = nb[k];
        const double ex = xi - x_[j], ey = yi - y_[j], ez = zi - z_[j];
        const double d2 = ex * ex + ey * ey + ez * ez;
        if (d2 >= d_pp2) continue;
        const double d = std::sqrt(d2);
        const double inv_d = d > 0 ? 1.0 / d : 0.0;
        const double nx = ex * inv_d, ny = ey * inv_d, nz = ez * inv_d;
        const double delta = d_pp - d;                                                     // overlap [m]
        const double ddot = -((vxi - vx_[j]) * nx + (vyi - vy_[j]) * ny + (vzi - vz_[j]) * nz);  // [m/s]
        const double f = normal_force(kpp, gpp, delta, ddot, noatt);
        fx += f * nx;
        fy += f * ny;
        fz += f * nz;
        mo_pp = std::max(mo_pp, delta);
        if constexpr (Energy) {
          const double fd = f - kpp * delta;  // dashpot part (after clipping)
          gx += fd * nx;
          gy += fd * ny;
          gz += fd * nz;
          u += 0.25 * kpp * delta * delta;  // each pair is visited from both sides
        }
      }
      // Particle-ball contact.
      {
        const double ex = xi - bxs, ey = yi - bys, ez = zi - bzs;
        const double d2 = ex * ex + ey * ey + ez * ez;
        if (d2 < d_pb2) {
          const double d = std::sqrt(d2);
          const double inv_d = d > 0 ? 1.0 / d : 0.0;
          const double nx = ex * inv_d, ny = ey * inv_d, nz = ez * inv_d;
          const double delta = d_pb - d;
          const double ddot = -((vxi - bvx) * nx + (vyi - bvy) * ny + (vzi - bvz) * nz);
          const double f = normal_force(kpb, gpb, delta, ddot, noatt);
          fx += f * nx;
          fy += f * ny;
          fz += f * nz;
          fbx -= f * nx;  // reaction on the ball
          fby -= f * ny;
          fbz -= f * nz;
          mo_pb = std::max(mo_pb, delta);
          if (track) ball_contact_step_[i] = step;
          if constexpr (Energy) {
            const double fd = f - kpb * delta;
            gx += fd * nx;
            gy += fd * ny;
            gz += fd * nz;
            u += 0.5 * kpb * delta * delta;
            gbx -= fd * nx;
            gby -= fd * ny;
            gbz -= fd * nz;
          }
        }
      }
      // Particle-wall contacts (signed distance: a body past the wall is still pushed back).
      {
        double f[3] = {0, 0, 0}, g[3] = {0, 0, 0};
        mo_pw = std::max(mo_pw, wall_contacts<Energy>(xi, yi, zi, vxi, vyi, vzi, rad, H, R, kpw, gpw, noatt,
                                                       ExplicitWalls, f, g, u));
        fx += f[0], fy += f[1], fz += f[2];
        if constexpr (Energy) gx += g[0], gy += g[1], gz += g[2];
      }
      ax_[i] = afx + fx * inv_m;
      ay_[i] = afy + fy * inv_m;
      az_[i] = afz + fz * inv_m;
      if constexpr (Energy) {
        efx_[i] = afx;
        efy_[i] = afy;
        efz_[i] = afz;
        edx_[i] = gx * inv_m;
        edy_[i] = gy * inv_m;
        edz_[i] = gz * inv_m;
        w_new += afx * dxs_[i] + afy * dys_[i] + afz * dzs_[i];
        d_new -= gx * inv_m * dxs_[i] + gy * inv_m * dys_[i] + gz * inv_m * dzs_[i];
      }
    }
    block_sums_[b] = {fbx, fby, fbz, 0.5 * m_ * w_new, 0.5 * m_ * d_new, u, gbx, gby, gbz, 0, 0, 0};
    block_max_[b] = {mo_pp, mo_pb, mo_pw, 0};
  });
  // Ball: reaction of the powder (summed in fixed block order), fictitious force, walls.
  double fb[3] = {0, 0, 0}, w_new = 0, d_new = 0, u = 0;
  double mo_pp = 0, mo_pb = 0, mo_pw = 0;
  for (int b = 0; b < nblocks; ++b) {
    fb[0] += block_sums_[b][0];
    fb[1] += block_sums_[b][1];
    fb[2] += block_sums_[b][2];
    w_new += block_sums_[b][3];
    d_new += block_sums_[b][4];
    u += block_sums_[b][5];
    mo_pp = std::max(mo_pp, block_max_[b][0]);
    mo_pb = std::max(mo_pb, block_max_[b][1]);
    mo_pw = std::max(mo_pw, block_max_[b][2]);
  }
  const Eigen::Vector3d af =
      fictitious_acceleration(motion_, vs, Eigen::Vector3d(bx_[0], bx_[1], bx_[2]), Eigen::Vector3d(bv_[0], bv_[1], bv_[2]));
  double g[3] = {0, 0, 0};  // dashpot part of the ball's forces [N]
  for (int b = 0; b < nblocks; ++b)
    for (int c = 0; c < 3; ++c) g[c] += block_sums_[b][6 + c];
  const double mo_bw = wall_contacts<Energy>(bx_[0], bx_[1], bx_[2], bv_[0], bv_[1], bv_[2], Rb_, H, R,
                                             bw_.kappa_kg_s2, bw_.gamma_kg_s, noatt, !exact_bw_, fb, g, u);
  for (int c = 0; c < 3; ++c) ba_[c] = af(c) + fb[c] / M_;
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
  const double dmin_pp = 2 * r_, dmin_pb = 2 * r_, dmin_pw = 2 * r_, dmin_bw = 2 * Rb_;
  max_overlap_[int(PairClass::ParticleParticle)] = std::max(max_overlap_[int(PairClass::ParticleParticle)], mo_pp / dmin_pp);
  max_overlap_[int(PairClass::ParticleBall)] = std::max(max_overlap_[int(PairClass::ParticleBall)], mo_pb / dmin_pb);
  max_overlap_[int(PairClass::ParticleWall)] = std::max(max_overlap_[int(PairClass::ParticleWall)], mo_pw / dmin_pw);
  max_overlap_[int(PairClass::BallWall)] = std::max(max_overlap_[int(PairClass::BallWall)], mo_bw / dmin_bw);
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
    kick_body(y_[i], z_[i], vx_[i], vy_[i], vz_[i], ax_[i], ay_[i], az_[i], wall_flags_[i], flow_f_[2 * i],
              flow_f_[2 * i + 1], h);
  });
  kick_body(bx_[1], bx_[2], bv_[0], bv_[1], bv_[2], ba_[0], ba_[1], ba_[2], ball_flags_, ball_flow_f_[0],
            ball_flow_f_[1], h);
}

void Simulation::update_energy_after_kick() {
  const int nblocks = static_cast<int>(block_sums_.size());
  for_each_index(nblocks, parallel_, [&](int b) {
    const int i0 = b * kBlock, i1 = std::min(n_, i0 + kBlock);
    double ke = 0;
    for (int i = i0; i < i1; ++i) ke += vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i];
    block_sums_[b][9] = ke;
  });
  double ke = 0;
  for (int b = 0; b < nblocks; ++b) ke += block_sums_[b][9];
  energy_.kinetic_j = 0.5 * m_ * ke + ball_kinetic_energy_j();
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

void Simulation::load_state(long step, const std::vector<double>& s) {
  const std::size_t expect = 1 + static_cast<std::size_t>(n_) * 14 + 9 + kPairClassCount +
                             (opt_.energy_balance ? static_cast<std::size_t>(n_) * 6 + 12 : 0);
  if (s.size() != expect)
    throw std::runtime_error("checkpoint state has " + std::to_string(s.size()) + " values, expected " +
                             std::to_string(expect));
  std::size_t k = 0;
  builds_ = static_cast<long>(s[k++]);
  for (int i = 0; i < n_; ++i) id_[i] = static_cast<int>(s[k++]);
  for (int i = 0; i < n_; ++i) ball_contact_step_[i] = static_cast<long>(s[k++]);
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
