#include "proximity.h"

#include <algorithm>
#include <cmath>

namespace millviz {

ProximityRecorder::ProximityRecorder(std::vector<double> thresholds_m, double r, int n, double hx, double hr,
                                     double skin)
    : d_(std::move(thresholds_m)), r_(r), n_(n), skin_(skin), hx_(hx), hr_(hr) {
  std::sort(d_.begin(), d_.end());
  d_.erase(std::unique(d_.begin(), d_.end()), d_.end());
  if (d_.empty() || d_.size() > 16) throw std::invalid_argument("proximity log needs 1..16 thresholds");
  closed_.resize(d_.size());
  px_.resize(n_), py_.resize(n_), pz_.resize(n_);
  const double reach = 2 * r_ + d_.back() + skin_;  // [m] candidate centre distance
  grid_ = CellGrid::covering({-hx_ - reach, -hr_ - reach, -hr_ - reach}, {hx_ + reach, hr_ + reach, hr_ + reach}, reach,
                             std::max(4096L, 8L * n_));
}

void ProximityRecorder::rebuild() {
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
  const std::size_t K = d_.size();
  std::vector<std::uint8_t> nk(ni.size(), static_cast<std::uint8_t>(K));
  std::vector<std::int64_t> ns(ni.size() * K, 0);
  std::size_t o = 0;
  for (std::size_t p = 0; p < ni.size() && o < ci_.size(); ++p) {
    while (o < ci_.size() && (ci_[o] < ni[p] || (ci_[o] == ni[p] && cj_[o] < nj[p]))) ++o;
    if (o < ci_.size() && ci_[o] == ni[p] && cj_[o] == nj[p]) {
      nk[p] = k0_[o];
      std::copy(start_.begin() + o * K, start_.begin() + (o + 1) * K, ns.begin() + p * K);
    }
  }
  ci_.swap(ni), cj_.swap(nj), k0_.swap(nk), start_.swap(ns);
  bx_ = px_, by_ = py_, bz_ = pz_;
  built_ = true;
  ++builds_;
}

void ProximityRecorder::after_step(const Simulation& sim) {
  const long st = sim.step_index();
  const auto X = sim.x(), Y = sim.y(), Z = sim.z();
  for (int id = 0; id < n_; ++id) px_[id] = X[id], py_[id] = Y[id], pz_[id] = Z[id];
  if (!built_) {
    rebuild();
  } else {
    SkinMonitor skin;  // displacements since the candidate build
    for (int id = 0; id < n_; ++id) {
      const double ex = px_[id] - bx_[id], ey = py_[id] - by_[id], ez = pz_[id] - bz_[id];
      skin.add(ex * ex + ey * ey + ez * ez);
    }
    if (skin.exceeded(skin_)) rebuild();
  }
  const std::size_t K = d_.size();
  const double two_r = 2 * r_;
  // Squared-distance bounds that decide most pairs without the square root; pairs between them take the
  // online check's exact expression, so the decision is the same bit for bit.
  const double out2 = (two_r + d_.back()) * (two_r + d_.back()) * (1 + 1e-9);
  const double in2 = d_.front() + two_r > 0 ? (two_r + d_.front()) * (two_r + d_.front()) * (1 - 1e-9) : -1.0;
  for (std::size_t p = 0; p < ci_.size(); ++p) {
    const int i = ci_[p], j = cj_[p];
    const double ex = px_[i] - px_[j], ey = py_[i] - py_[j], ez = pz_[i] - pz_[j];
    const double s2 = ex * ex + ey * ey + ez * ez;
    std::size_t k;
    if (s2 > out2) {
      k = K;
    } else if (s2 < in2) {
      k = 0;
    } else {
      const double gap = std::sqrt(s2) - two_r;  // surface gap [m], as the online check computes it
      k = 0;
      while (k < K && !(gap <= d_[k])) ++k;
    }
    const std::size_t old = k0_[p];
    if (k == old) continue;
    if (k < old) {
      for (std::size_t q = k; q < old; ++q) start_[p * K + q] = st;  // entering thresholds k..old-1
    } else {
      for (std::size_t q = old; q < k; ++q) closed_[q].push_back({i, j, start_[p * K + q], st - 1});
    }
    k0_[p] = static_cast<std::uint8_t>(k);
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
  for (auto& c : closed_) c = r.vec<ProximityInterval>();
  auto oi = r.vec<std::int32_t>(), oj = r.vec<std::int32_t>();
  auto ok = r.vec<std::uint8_t>();
  auto os = r.vec<std::int64_t>();
  const std::size_t K = d_.size();
  if (oj.size() != oi.size() || ok.size() != oi.size() || os.size() != oi.size() * K) r.fail("open proximity state");
  // the open pairs become the candidate list; the first after_step rebuilds it around them
  ci_ = std::move(oi), cj_ = std::move(oj), k0_ = std::move(ok), start_ = std::move(os);
  built_ = false;
}

}  // namespace millviz
