#include "observers.h"
#include "stats.h"

#include <algorithm>
#include <cmath>

namespace millviz {

void ImpactLog::after_step(const Simulation& sim) {
  const int n = sim.particle_count();
  if (mark_.size() != static_cast<std::size_t>(3 * n)) mark_.assign(3 * static_cast<std::size_t>(n), 0);
  const double t = sim.time_s();
  for (int w = 0; w < 3; ++w) {
    const double gap = sim.ball_wall_gap(w);
    now_[w].clear();
    if (!open_[w]) {
      if (gap >= gap_m_) continue;
      open_[w] = true;
      Impact& im = cur_[w];
      im = Impact{};
      im.t_start_s = t;
      im.wall = w;
      im.normal_speed_m_s = sim.ball_wall_normal_speed(w);
      im.ke_before_j = sim.ball_kinetic_energy_j();
      im.min_gap_m = gap;
    }
    Impact& im = cur_[w];
    im.min_gap_m = std::min(im.min_gap_m, gap);
    // compressed: overlapping the ball at this step and overlapping wall w
    const long step = sim.step_index();
    for (int i = 0; i < n; ++i) {
      if (sim.last_ball_contact_step(i) != step) continue;
      if (sim.particle_wall_gap(i, w) >= 0.0) continue;
      now_[w].push_back(i);
      char& m = mark_[static_cast<std::size_t>(w) * n + i];
      if (!m) {
        m = 1;
        im.compressed.push_back(i);
      }
    }
    if (gap > gap_m_) {
      im.t_end_s = t;
      im.ke_after_j = sim.ball_kinetic_energy_j();
      im.normal_speed_after_m_s = -sim.ball_wall_normal_speed(w);
      std::sort(im.compressed.begin(), im.compressed.end());
      for (int i : im.compressed) mark_[static_cast<std::size_t>(w) * n + i] = 0;
      done_.push_back(std::move(im));
      open_[w] = false;
    }
  }
}


namespace {
void put_impact(ByteWriter& w, const Impact& im) {
  w.pod(im.t_start_s), w.pod(im.t_end_s), w.pod(im.wall), w.pod(im.normal_speed_m_s), w.pod(im.normal_speed_after_m_s),
      w.pod(im.ke_before_j), w.pod(im.ke_after_j), w.pod(im.min_gap_m);
  w.vec(im.compressed);
}
Impact get_impact(ByteReader& r) {
  Impact im;
  im.t_start_s = r.pod<double>(), im.t_end_s = r.pod<double>(), im.wall = r.pod<int>();
  im.normal_speed_m_s = r.pod<double>(), im.normal_speed_after_m_s = r.pod<double>(), im.ke_before_j = r.pod<double>(), im.ke_after_j = r.pod<double>();
  im.min_gap_m = r.pod<double>();
  im.compressed = r.vec<int>();
  return im;
}
}  // namespace

void ImpactLog::save(ByteWriter& w) const {
  w.pod(gap_m_);
  for (int k = 0; k < 3; ++k) {
    w.pod<std::uint8_t>(open_[k]);
    put_impact(w, cur_[k]);
    w.vec(now_[k]);
  }
  w.vec(mark_);
  w.pod<std::uint64_t>(done_.size());
  for (const auto& im : done_) put_impact(w, im);
}

void ImpactLog::load(ByteReader& r) {
  if (r.pod<double>() != gap_m_) r.fail("impact gap differs");
  for (int k = 0; k < 3; ++k) {
    open_[k] = r.pod<std::uint8_t>() != 0;
    cur_[k] = get_impact(r);
    now_[k] = r.vec<int>();
  }
  mark_ = r.vec<char>();
  const auto n = r.pod<std::uint64_t>();
  done_.clear();
  for (std::uint64_t k = 0; k < n; ++k) done_.push_back(get_impact(r));
  // consistency: walls 0..2, particle ids below the particle count the marks imply
  if (mark_.size() % 3 != 0) r.fail("impact log: marks of " + std::to_string(mark_.size()) + " entries");
  const long np = static_cast<long>(mark_.size() / 3);
  auto ids_ok = [&](const std::vector<int>& v) {
    for (int id : v)
      if (id < 0 || (np > 0 && id >= np)) return false;
    return true;
  };
  for (int k = 0; k < 3; ++k)
    if (cur_[k].wall < 0 || cur_[k].wall > 2 || !ids_ok(cur_[k].compressed) || !ids_ok(now_[k])) r.fail("impact log: open impact " + std::to_string(k));
  for (const auto& im : done_)
    if (im.wall < 0 || im.wall > 2 || !ids_ok(im.compressed)) r.fail("impact log: a closed impact's wall or particle ids");
}

SnapshotRecord capture_snapshot(const Simulation& sim) {
  SnapshotRecord r;
  r.step = sim.step_index();
  r.t_s = sim.time_s();
  const int n = sim.particle_count();
  const auto X = sim.x(), Y = sim.y(), Z = sim.z(), VX = sim.vx(), VY = sim.vy(), VZ = sim.vz();
  for (auto* v : {&r.x, &r.y, &r.z, &r.vx, &r.vy, &r.vz}) v->resize(n);
  for (int id = 0; id < n; ++id) {
    r.x[id] = X[id], r.y[id] = Y[id], r.z[id] = Z[id];
    r.vx[id] = VX[id], r.vy[id] = VY[id], r.vz[id] = VZ[id];
  }
  r.ball_x = sim.ball_position();
  r.ball_v = sim.ball_velocity();
  return r;
}

Histogram x_histogram(const Scene& scene, const SnapshotRecord& snap, double bin_m) {
  Histogram h;
  h.t_s = snap.t_s;
  const double H = scene.half_length_m();
  h.bin_m = bin_m;
  const int nb = static_cast<int>(std::ceil(2 * H / bin_m - 1e-9));
  h.x_lo_m = -0.5 * nb * bin_m;  // bins centred on the vial
  h.counts.assign(nb, 0);
  const auto& xs = snap.x;
  for (std::size_t id = 0; id < xs.size(); ++id) {
    const double x = xs[id];
    int b = static_cast<int>(std::floor((x - h.x_lo_m) / bin_m));
    h.counts[std::clamp(b, 0, nb - 1)]++;
  }
  return h;
}

Compactness compactness(const Scene& scene, const Simulation& sim) {
  const int n = sim.particle_count();
  const double R = scene.vial_radius_m, H = scene.half_length_m(), r = scene.particle_radius_m(), d = scene.particle_diameter_m;
  const auto X = sim.x(), Y = sim.y(), Z = sim.z();
  std::vector<double> xs(static_cast<std::size_t>(n));
  long near = 0, near2 = 0, contact = 0;
  for (int id = 0; id < n; ++id) {
    const double x = X[id], y = Y[id], z = Z[id];
    const double lateral = R - std::sqrt(y * y + z * z) - r, base = H - std::abs(x) - r;  // surface gaps [m]
    const double gap = std::min(lateral, base);
    near += gap <= d, near2 += gap <= 2 * d, contact += gap <= 0;
    xs[static_cast<std::size_t>(id)] = x;  // by id: the quantiles do not depend on the storage order
  }
  Compactness c;
  if (n == 0) return c;
  c.near_wall_fraction = static_cast<double>(near) / n;
  c.near_wall2_fraction = static_cast<double>(near2) / n;
  c.wall_contact_fraction = static_cast<double>(contact) / n;
  const double q05 = quantile_select(xs, 0.05), q95 = quantile_select(xs, 0.95);
  c.x_extent90_m = q95 - q05;
  return c;
}

std::vector<long> steps_for_times(const std::vector<double>& t, double dt) {
  std::vector<long> s;
  for (double x : t) s.push_back(std::lround(x / dt));
  std::sort(s.begin(), s.end());
  s.erase(std::unique(s.begin(), s.end()), s.end());
  return s;
}

FrameRecord capture_frame(const Simulation& sim) {
  FrameRecord f;
  f.step = sim.step_index();
  const int n = sim.particle_count();
  const auto X = sim.x(), Y = sim.y(), Z = sim.z();
  f.xyz.resize(3 * static_cast<std::size_t>(n));
  for (int id = 0; id < n; ++id) {
    f.xyz[3 * id] = static_cast<float>(X[id]);
    f.xyz[3 * id + 1] = static_cast<float>(Y[id]);
    f.xyz[3 * id + 2] = static_cast<float>(Z[id]);
  }
  const auto b = sim.ball_position();
  f.ball = {static_cast<float>(b.x), static_cast<float>(b.y), static_cast<float>(b.z)};
  return f;
}

}  // namespace millviz
