#include "initial_state.h"

#include <cmath>
#include <utility>

#include "io.h"
#include "rng.h"

namespace millviz {

namespace {

// Lattice points (y, z) [m] of one layer: spacing a, inside the disc of the block radius.
std::vector<std::pair<double, double>> layer_points(const Mechanics& s) {
  const double a = s.lattice_spacing_m;
  std::vector<std::pair<double, double>> layer;
  const int K = static_cast<int>(std::floor(s.block_radius_m / a + 1e-9));
  for (int j = -K; j <= K; ++j)
    for (int k = -K; k <= K; ++k) {
      const double yy = j * a, zz = k * a;
      if (yy * yy + zz * zz <= s.block_radius_m * s.block_radius_m * (1 + 1e-12)) layer.emplace_back(yy, zz);
    }
  if (s.particle_count > 0 && layer.empty())
    throw SceneError(s.source + ": [initial] block_radius_m = " + fmt(s.block_radius_m) +
                     " holds no lattice point at lattice_spacing_m = " + fmt(a));
  return layer;
}

// Notes when the array touches a wall or overlaps itself; SceneError when it does not fit the vial.
void check_array(const Mechanics& s, const InitialState& st, std::vector<std::string>& notes) {
  const int n = s.particle_count;
  if (n <= 0) return;
  const double H = s.half_length_m(), R = s.vial_radius_m, r = s.particle_radius_m();
  const double xmax = st.x[n - 1];
  if (s.block_x_min_m < -H + r - 1e-12 || xmax > H - r + 1e-12 || s.block_radius_m > R - r + 1e-12)
    notes.push_back("initial array touches or crosses a wall (x from " + fmt(s.block_x_min_m) + " to " + fmt_sig(xmax, 6) +
                    " m, disc radius " + fmt(s.block_radius_m) + " m)");
  if (s.lattice_spacing_m < s.particle_diameter_m)
    notes.push_back("initial array overlaps: lattice_spacing_m = " + fmt(s.lattice_spacing_m) + " < particle diameter");
  if (xmax > H + r || s.block_radius_m > R + r)
    throw SceneError(s.source + ": the initial array of " + std::to_string(n) +
                     " particles does not fit the vial (last layer at x = " + fmt_sig(xmax, 6) + " m; bases at +-" + fmt_sig(H, 6) +
                     " m); lower [charge] particle_count or [initial] lattice_spacing_m");
}

// SceneError when the ball starts outside the vial; a note when particles start overlapping it.
void check_ball(const Mechanics& s, const InitialState& st, std::vector<std::string>& notes) {
  const double H = s.half_length_m(), R = s.vial_radius_m, r = s.particle_radius_m(), Rb = s.ball_radius_m();
  const double bx[3] = {st.ball.x, st.ball.y, st.ball.z};
  const double rho = std::hypot(bx[1], bx[2]);
  if (std::abs(bx[0]) > H - Rb || rho > R - Rb)
    throw SceneError(s.source + ": [initial] ball_position_m puts the ball outside the vial");
  int ball_overlaps = 0;
  for (int i = 0; i < s.particle_count; ++i) {
    const double d = std::sqrt((st.x[i] - bx[0]) * (st.x[i] - bx[0]) + (st.y[i] - bx[1]) * (st.y[i] - bx[1]) +
                               (st.z[i] - bx[2]) * (st.z[i] - bx[2]));
    ball_overlaps += d < r + Rb;
  }
  if (ball_overlaps > 0) notes.push_back(std::to_string(ball_overlaps) + " particles start overlapping the ball");
}

// The seed's realisation (docs/results.md "What a seed does"): every body (particles by id, then the ball) displaced by a
// uniform random offset in [-jitter, jitter) per axis [m], from the counter-based stream InitialJitter.
void jitter(const Mechanics& s, InitialState& st) {
  if (s.initial_jitter_m <= 0) return;
  auto offset = [&](int axis, int body) {
    const std::uint64_t u = random_u64(RngStream::InitialJitter, s.seed, static_cast<std::uint64_t>(axis),
                                       static_cast<std::uint64_t>(body));
    const double unit = static_cast<double>(u >> 11) * 0x1.0p-53;  // uniform in [0, 1)
    return s.initial_jitter_m * (2 * unit - 1);
  };
  const int n = s.particle_count;
  for (int i = 0; i < n; ++i) st.x[i] += offset(0, i), st.y[i] += offset(1, i), st.z[i] += offset(2, i);
  st.ball.x += offset(0, n), st.ball.y += offset(1, n), st.ball.z += offset(2, n);
}

}  // namespace

InitialState initial_state(const Mechanics& s) {
  const std::vector<std::pair<double, double>> layer = layer_points(s);
  const int n = s.particle_count;
  const double a = s.lattice_spacing_m;  // [m]
  InitialState st;
  st.x.resize(n);
  st.y.resize(n);
  st.z.resize(n);
  for (int i = 0; i < n; ++i) {  // particle i: layer i / (points per layer), point i mod that
    const int l = i / static_cast<int>(layer.size());
    const auto& p = layer[i % layer.size()];
    st.x[i] = s.block_x_min_m + l * a;
    st.y[i] = p.first;
    st.z[i] = p.second;
  }
  check_array(s, st, st.notes);
  st.ball = {s.ball_position_m[0], s.ball_position_m[1], s.ball_position_m[2]};
  check_ball(s, st, st.notes);
  jitter(s, st);
  return st;
}

}  // namespace millviz
