#include "observers.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "io.h"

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
      std::sort(im.compressed.begin(), im.compressed.end());
      for (int i : im.compressed) mark_[static_cast<std::size_t>(w) * n + i] = 0;
      done_.push_back(std::move(im));
      open_[w] = false;
    }
  }
}

std::string ImpactLog::csv() const {
  std::ostringstream o;
  o << "t_start_s,t_end_s,wall,normal_speed_m_s,ke_before_J,ke_after_J,min_gap_m,n_compressed,compressed_ids\n";
  for (const auto& im : done_) {
    o << fmt(im.t_start_s) << ',' << fmt(im.t_end_s) << ',' << wall_name(im.wall) << ',' << fmt(im.normal_speed_m_s)
      << ',' << fmt(im.ke_before_j) << ',' << fmt(im.ke_after_j) << ',' << fmt(im.min_gap_m) << ','
      << im.compressed.size() << ',';
    for (std::size_t k = 0; k < im.compressed.size(); ++k) o << (k ? " " : "") << im.compressed[k];
    o << '\n';
  }
  return o.str();
}

Histogram x_histogram(const Simulation& sim, double bin_m) {
  Histogram h;
  h.t_s = sim.time_s();
  const double H = sim.scene().half_length_m();
  h.bin_m = bin_m;
  const int nb = static_cast<int>(std::ceil(2 * H / bin_m - 1e-9));
  h.x_lo_m = -0.5 * nb * bin_m;  // bins centred on the vial
  h.counts.assign(nb, 0);
  const auto xs = sim.x();
  for (int id = 0; id < sim.particle_count(); ++id) {
    const double x = xs[id];
    int b = static_cast<int>(std::floor((x - h.x_lo_m) / bin_m));
    h.counts[std::clamp(b, 0, nb - 1)]++;
  }
  return h;
}

std::string histograms_csv(const std::vector<Histogram>& hs, int n) {
  std::ostringstream o;
  o << "t_s,x_lo_m,x_hi_m,x_center_m,count,fraction,f_per_m\n";
  for (const auto& h : hs)
    for (std::size_t b = 0; b < h.counts.size(); ++b) {
      const double lo = h.x_lo_m + b * h.bin_m;
      const double frac = n > 0 ? static_cast<double>(h.counts[b]) / n : 0.0;
      o << fmt(h.t_s) << ',' << fmt(lo) << ',' << fmt(lo + h.bin_m) << ',' << fmt(lo + 0.5 * h.bin_m) << ','
        << h.counts[b] << ',' << fmt(frac) << ',' << fmt(frac / h.bin_m) << '\n';
    }
  return o.str();
}

std::string vtk_snapshot(const Simulation& sim, const std::vector<double>* alpha) {
  const int n = sim.particle_count();
  std::ostringstream o;
  o.precision(9);
  o << "# vtk DataFile Version 3.0\n"
    << "millviz snapshot scene=" << sim.scene().name << " t_s=" << fmt(sim.time_s()) << " step=" << sim.step_index()
    << " (vial frame, SI units)\nASCII\nDATASET POLYDATA\n";
  o << "POINTS " << n + 1 << " double\n";
  for (int i = 0; i < n; ++i) o << sim.x()[i] << ' ' << sim.y()[i] << ' ' << sim.z()[i] << '\n';
  const Vec3 b = sim.ball_position(), bv = sim.ball_velocity();
  o << b.x << ' ' << b.y << ' ' << b.z << '\n';
  o << "VERTICES " << n + 1 << ' ' << 2 * (n + 1) << '\n';
  for (int i = 0; i <= n; ++i) o << "1 " << i << '\n';
  o << "POINT_DATA " << n + 1 << "\nSCALARS id int 1\nLOOKUP_TABLE default\n";
  for (int i = 0; i <= n; ++i) o << i << '\n';
  o << "SCALARS kind int 1\nLOOKUP_TABLE default\n";
  for (int i = 0; i <= n; ++i) o << (i == n ? 1 : 0) << '\n';
  o << "SCALARS radius double 1\nLOOKUP_TABLE default\n";
  for (int i = 0; i < n; ++i) o << sim.scene().particle_radius_m() << '\n';
  o << sim.scene().ball_radius_m() << '\n';
  if (alpha) {
    o << "SCALARS alpha double 1\nLOOKUP_TABLE default\n";
    for (int i = 0; i < n; ++i) o << (*alpha)[i] << '\n';
    o << 0 << '\n';
  }
  o << "VECTORS velocity double\n";
  for (int i = 0; i < n; ++i) o << sim.vx()[i] << ' ' << sim.vy()[i] << ' ' << sim.vz()[i] << '\n';
  o << bv.x << ' ' << bv.y << ' ' << bv.z << '\n';
  return o.str();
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
