#include "proximity.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace millviz {

ProximityRecorder::ProximityRecorder(std::vector<double> thresholds_m, double r, int n, double hx, double hr,
                                     double skin)
    : d_(std::move(thresholds_m)), r_(r), n_(n), skin_(skin), hx_(hx), hr_(hr) {
  std::sort(d_.begin(), d_.end());
  d_.erase(std::unique(d_.begin(), d_.end()), d_.end());
  if (d_.empty() || d_.size() > 16) throw std::invalid_argument("proximity log needs 1..16 thresholds");
  closed_.resize(d_.size());
  px_.resize(n_), py_.resize(n_), pz_.resize(n_);
  qx_.resize(n_), qy_.resize(n_), qz_.resize(n_);
  is_moved_.assign(n_, 0);
  mark_.assign(n_, 0);
  pairs_of_.resize(n_);
  max_moved_ = static_cast<std::size_t>(std::max(64, n_ / 4));
  const double reach = 2 * r_ + d_.back() + skin_;  // [m] candidate centre distance
  grid_ = CellGrid::covering({-hx_ - reach, -hr_ - reach, -hr_ - reach}, {hx_ + reach, hr_ + reach, hr_ + reach}, reach,
                             std::max(4096L, 8L * n_));
}

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

void ProximityRecorder::full_build(long step) {
  // Candidate pairs: centre distance <= 2 r + d_max + skin [m], from cells at least that size over the
  // vial's bounding box (particles outside fall in its edge cells), each row sorted by j.
  const double reach = 2 * r_ + d_.back() + skin_;
  const double reach2 = reach * reach;
  cell_of_.resize(n_);
  for (int id = 0; id < n_; ++id) cell_of_[id] = grid_.cell_at(px_[id], py_[id], pz_[id]);
  grid_.sort(cell_of_);
  std::vector<std::int32_t> ni, nj;
  ni.reserve(ci_.size() + 1024), nj.reserve(ci_.size() + 1024);
  std::vector<std::int32_t> row;
  for (int i = 0; i < n_; ++i) {
    row.clear();
    grid_.for_each_near(cell_of_[i], [&](int j) {
      if (j <= i) return;
      const double ex = px_[i] - px_[j], ey = py_[i] - py_[j], ez = pz_[i] - pz_[j];
      if (ex * ex + ey * ey + ez * ez <= reach2) row.push_back(j);
    });
    std::sort(row.begin(), row.end());
    for (int j : row) ni.push_back(i), nj.push_back(j);
  }
  // carry the open intervals over (every pair in range is within reach, so it is in the new list)
  std::vector<std::size_t> old(ci_.size());
  for (std::size_t o = 0; o < old.size(); ++o) old[o] = o;
  std::sort(old.begin(), old.end(), [&](std::size_t a, std::size_t b) {
    return ci_[a] < ci_[b] || (ci_[a] == ci_[b] && cj_[a] < cj_[b]);
  });
  const std::size_t K = d_.size();
  std::vector<std::uint8_t> nk(ni.size(), static_cast<std::uint8_t>(K));
  std::vector<std::int64_t> ns(ni.size() * K, 0);
  std::size_t o = 0;
  std::vector<char> kept(old.size(), 0);
  for (std::size_t p = 0; p < ni.size() && o < old.size(); ++p) {
    while (o < old.size() && (ci_[old[o]] < ni[p] || (ci_[old[o]] == ni[p] && cj_[old[o]] < nj[p]))) ++o;
    if (o < old.size() && ci_[old[o]] == ni[p] && cj_[old[o]] == nj[p]) {
      nk[p] = k0_[old[o]];
      std::copy(start_.begin() + old[o] * K, start_.begin() + (old[o] + 1) * K, ns.begin() + p * K);
      kept[o] = 1;
    }
  }
  // an open pair now beyond the reach (it jumped out of range within one step) stays until the sweep
  // below closes its intervals
  for (std::size_t q = 0; q < old.size(); ++q)
    if (!kept[q] && k0_[old[q]] < K) {
      ni.push_back(ci_[old[q]]), nj.push_back(cj_[old[q]]), nk.push_back(k0_[old[q]]);
      ns.insert(ns.end(), start_.begin() + old[q] * K, start_.begin() + (old[q] + 1) * K);
    }
  ci_.swap(ni), cj_.swap(nj), k0_.swap(nk), start_.swap(ns);
  build_shift_ = shift_;
  ax_.resize(n_), ay_.resize(n_), az_.resize(n_);
  for (int id = 0; id < n_; ++id) ax_[id] = px_[id] - shift_[0], ay_[id] = py_[id] - shift_[1], az_[id] = pz_[id] - shift_[2];
  path_.assign(n_, 0.0);
  for (int id : moved_) is_moved_[id] = 0;
  moved_.clear();
  for (auto& v : pairs_of_) v.clear();
  for (std::size_t p = 0; p < ci_.size(); ++p) {
    pairs_of_[ci_[p]].push_back(static_cast<std::int32_t>(p));
    pairs_of_[cj_[p]].push_back(static_cast<std::int32_t>(p));
  }
  wake_.assign(ci_.size(), 0.0);
  for (std::size_t p = 0; p < ci_.size(); ++p) wake_[p] = check_pair(p, step);  // path_ is 0 here  // every pair, exactly, at this step
  built_ = true;
  ++builds_;
}

void ProximityRecorder::add_pair(int a, int b) {
  const auto p = static_cast<std::int32_t>(ci_.size());
  ci_.push_back(std::min(a, b)), cj_.push_back(std::max(a, b));
  k0_.push_back(static_cast<std::uint8_t>(d_.size()));
  start_.insert(start_.end(), d_.size(), 0);
  pairs_of_[a].push_back(p);
  pairs_of_[b].push_back(p);
  wake_.push_back(-kInf);  // checked at this step
}

void ProximityRecorder::reanchor(const std::vector<int>& fast, long step) {
  (void)step;
  for (int i : fast) {
    ax_[i] = px_[i] - shift_[0], ay_[i] = py_[i] - shift_[1], az_[i] = pz_[i] - shift_[2];
    if (!is_moved_[i]) is_moved_[i] = 1, moved_.push_back(i);
    ++anchors_;
  }
  // Every body now within 2 r + d_max + 1.5 skin of a re-anchored one becomes its candidate: then a pair
  // left out cannot come within 2 r + d_max before one of the two moves half a skin from its anchor. A
  // body not re-anchored is within half a skin of its grid position (relative to the mean position),
  // so the grid, searched around the point shifted by the mean's motion since the build, finds it within
  // one more half skin; the re-anchored ones are searched directly.
  const double sx = shift_[0] - build_shift_[0], sy = shift_[1] - build_shift_[1], sz = shift_[2] - build_shift_[2];
  const double rs = 2 * r_ + d_.back() + 1.5 * skin_, rs2 = rs * rs;
  const int rings = static_cast<int>(std::ceil((rs + 0.5 * skin_) / grid_.cell_m()));
  for (int i : fast) {
    ++stamp_;
    mark_[i] = stamp_;
    for (std::int32_t p : pairs_of_[i]) mark_[ci_[p] == i ? cj_[p] : ci_[p]] = stamp_;
    auto consider = [&](int j) {
      if (mark_[j] == stamp_) return;
      const double ex = px_[i] - px_[j], ey = py_[i] - py_[j], ez = pz_[i] - pz_[j];
      if (ex * ex + ey * ey + ez * ez > rs2) return;
      mark_[j] = stamp_;
      add_pair(i, j);
    };
    grid_.for_each_within(grid_.cell_at(px_[i] - sx, py_[i] - sy, pz_[i] - sz), rings, [&](int j) {
      if (!is_moved_[j]) consider(j);
    });
    for (int j : moved_) consider(j);
  }
}

double ProximityRecorder::check_pair(std::size_t p, long st) {
  ++pair_checks_;
  const std::size_t K = d_.size();
  const double two_r = 2 * r_;
  // Squared-distance bounds that decide most pairs without the square root; pairs between them take the
  // online check's exact expression, so the decision is the same bit for bit.
  const double out2 = (two_r + d_.back()) * (two_r + d_.back()) * (1 + 1e-9);
  const double in2 = d_.front() + two_r > 0 ? (two_r + d_.front()) * (two_r + d_.front()) * (1 - 1e-9) : -1.0;
  const int i = ci_[p], j = cj_[p];
  const double ex = px_[i] - px_[j], ey = py_[i] - py_[j], ez = pz_[i] - pz_[j];
  const double s2 = ex * ex + ey * ey + ez * ez;
  const double s = std::sqrt(s2);  // centre distance [m]
  std::size_t k;
  if (s2 > out2) {
    k = K;
  } else if (s2 < in2) {
    k = 0;
  } else {
    const double gap = s - two_r;  // surface gap [m], as the online check computes it
    k = 0;
    while (k < K && !(gap <= d_[k])) ++k;
  }
  const std::size_t old = k0_[p];
  if (k < old) {
    for (std::size_t q = k; q < old; ++q) start_[p * K + q] = st;  // entering thresholds k..old-1
  } else if (k > old) {
    for (std::size_t q = old; q < k; ++q) closed_[q].push_back({i, j, start_[p * K + q], st - 1});
  }
  k0_[p] = static_cast<std::uint8_t>(k);
  // Safe margin: the centre distance to the nearest threshold, less a slack far above rounding.
  double m = kInf;
  for (std::size_t q = 0; q < K; ++q) m = std::min(m, std::abs(s - (two_r + d_[q])));
  return std::max(0.0, m * (1 - 1e-9) - 1e-13);
}

void ProximityRecorder::after_step(const Simulation& sim) {
  const long st = sim.step_index();
  const auto X = sim.x(), Y = sim.y(), Z = sim.z();
  for (int id = 0; id < n_; ++id) px_[id] = X[id], py_[id] = Y[id], pz_[id] = Z[id];
  // The powder's mean position: pair distances do not change under a common translation, and the
  // granular body travels between the bases as a whole, so motion is measured relative to it.
  double tx = 0, ty = 0, tz = 0;
  for (int id = 0; id < n_; ++id) tx += px_[id], ty += py_[id], tz += pz_[id];
  shift_ = {tx / n_, ty / n_, tz / n_};
  if (!built_) {
    full_build(st);
    for (int id = 0; id < n_; ++id) qx_[id] = px_[id] - shift_[0], qy_[id] = py_[id] - shift_[1], qz_[id] = pz_[id] - shift_[2];
    return;
  }
  // Path lengths (L1 steps bound the Euclidean ones) and the bodies past half a skin from their anchor,
  // both relative to the mean position [m].
  const double lim2 = 0.25 * skin_ * skin_;
  std::vector<int>& fast = fast_scratch_;
  fast.clear();
  for (int id = 0; id < n_; ++id) {
    const double rx = px_[id] - shift_[0], ry = py_[id] - shift_[1], rz = pz_[id] - shift_[2];
    path_[id] += std::abs(rx - qx_[id]) + std::abs(ry - qy_[id]) + std::abs(rz - qz_[id]);
    qx_[id] = rx, qy_[id] = ry, qz_[id] = rz;
    const double ex = rx - ax_[id], ey = ry - ay_[id], ez = rz - az_[id];
    if (ex * ex + ey * ey + ez * ez > lim2) fast.push_back(id);
  }
  if (!fast.empty()) {
    if (moved_.size() + fast.size() > max_moved_) {
      full_build(st);  // too many bodies re-anchored: one full build is cheaper
      return;
    }
    reanchor(fast, st);
  }
  // A pair whose two path lengths together grew by its margin since its check may have crossed a
  // threshold: only those are checked.
  for (std::size_t p = 0; p < ci_.size(); ++p) {
    const double sum = path_[ci_[p]] + path_[cj_[p]];
    if (sum >= wake_[p]) wake_[p] = sum + check_pair(p, st);
  }
}

std::vector<ProximityInterval> ProximityRecorder::intervals(std::size_t k, long last_step) const {
  std::vector<ProximityInterval> out;
  for_each_interval(k, last_step, [&](const ProximityInterval& v) { out.push_back(v); });
  return out;
}

std::size_t ProximityRecorder::interval_count() const {
  std::size_t n = 0;
  for (const auto& c : closed_) n += c.size();
  for (std::size_t p = 0; p < ci_.size(); ++p) n += d_.size() - k0_[p];
  return n;
}

void ProximityRecorder::save(ByteWriter& w) const {
  w.vec(d_);
  for (const auto& c : closed_) w.vec(c);
  // open intervals as (i, j, k0, starts)
  std::vector<std::int32_t> oi, oj;
  std::vector<std::uint8_t> ok;
  std::vector<std::int64_t> os;
  const std::size_t K = d_.size();
  for (std::size_t p = 0; p < ci_.size(); ++p) {
    if (k0_[p] == K) continue;
    oi.push_back(ci_[p]), oj.push_back(cj_[p]), ok.push_back(k0_[p]);
    os.insert(os.end(), start_.begin() + p * K, start_.begin() + (p + 1) * K);
  }
  w.vec(oi), w.vec(oj), w.vec(ok), w.vec(os);
}

void ProximityRecorder::load(ByteReader& r) {
  if (r.vec<double>() != d_) r.fail("proximity thresholds differ");
  for (auto& c : closed_) {
    c = r.vec<ProximityInterval>();
    for (const auto& v : c)
      if (v.i < 0 || v.j <= v.i || v.j >= n_ || v.first < 0 || v.last < v.first - 1) r.fail("proximity interval out of range");
  }
  auto oi = r.vec<std::int32_t>(), oj = r.vec<std::int32_t>();
  auto ok = r.vec<std::uint8_t>();
  auto os = r.vec<std::int64_t>();
  const std::size_t K = d_.size();
  if (oj.size() != oi.size() || ok.size() != oi.size() || os.size() != oi.size() * K) r.fail("open proximity state");
  for (std::size_t p = 0; p < oi.size(); ++p)
    if (oi[p] < 0 || oj[p] <= oi[p] || oj[p] >= n_ || ok[p] > K) r.fail("open proximity pair out of range");
  // the open pairs become the candidate list; the first after_step rebuilds it around them
  ci_ = std::move(oi), cj_ = std::move(oj), k0_ = std::move(ok), start_ = std::move(os);
  built_ = false;
}

}  // namespace millviz
