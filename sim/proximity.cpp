#include "proximity.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace millviz {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr long kMaxAnchorCells = 1L << 22;  // anchor-grid cells beyond which the cells grow
}  // namespace

ProximityRecorder::ProximityRecorder(std::vector<double> thresholds_m, double r, int n, double hx, double hr,
                                     double skin)
    : d_(std::move(thresholds_m)), r_(r), n_(n), skin_(skin), hx_(hx), hr_(hr) {
  std::sort(d_.begin(), d_.end());
  d_.erase(std::unique(d_.begin(), d_.end()), d_.end());
  if (d_.empty() || d_.size() > 16) throw std::invalid_argument("proximity log needs 1..16 thresholds");
  if (!(skin_ > 0)) throw std::invalid_argument("proximity log needs a positive skin");
  const std::size_t K = d_.size();
  closed_.resize(K);
  // Squared-distance bounds a relative 1e-9 inside each threshold's centre distance 2 r + d_k [m^2]: far
  // above rounding, so a squared distance strictly between them decides "in range" as the exact gap
  // expression does.
  const double two_r = 2 * r_;
  in2_.resize(K), out2_.resize(K);
  for (std::size_t k = 0; k < K; ++k) {
    const double c = two_r + d_[k];  // [m]
    out2_[k] = c * c * (1 + 1e-9);
    in2_[k] = c > 0 ? c * c * (1 - 1e-9) : -1.0;
  }
  // Level k (in range of thresholds k..K-1 only) holds for sure while out2[k-1] < s^2 < in2[k].
  band_lo_.resize(K + 1), band_hi_.resize(K + 1);
  for (std::size_t k = 0; k <= K; ++k) {
    band_lo_[k] = k > 0 ? out2_[k - 1] : -kInf;
    band_hi_[k] = k < K ? in2_[k] : kInf;
  }
  px_.resize(n_), py_.resize(n_), pz_.resize(n_);
  node_.assign(n_, AnchorNode{});
  mark_.assign(n_, 0);
  pairs_of_.resize(n_);
  // Anchor grid (its cells only; the bodies are in linked lists, head_) over twice the vial's extent plus
  // the search radius, positions being relative to the mean: cells of at least the largest search radius,
  // 2 r + d_max + 2 skin [m] (a re-anchored body's reach 2 r + d_max + 1.5 skin plus the half skin the
  // others may be from their anchors); a search visits only the cells that meet its ball.
  const double search = two_r + d_.back() + 2.0 * skin_;  // [m]
  const std::array<double, 3> half = {2 * hx_ + search, 2 * hr_ + search, 2 * hr_ + search};
  grid_ = CellGrid::covering({-half[0], -half[1], -half[2]}, half, search, kMaxAnchorCells);
  head_.assign(static_cast<std::size_t>(grid_.cell_count()), -1);
  gcell_of_.assign(n_, -1);
}

void ProximityRecorder::grid_insert(int id, int cell) {
  gcell_of_[id] = cell;
  AnchorNode& a = node_[id];
  a.prev = -1;
  a.next = head_[cell];
  if (head_[cell] >= 0) node_[head_[cell]].prev = id;
  head_[cell] = id;
}

void ProximityRecorder::grid_remove(int id) {
  const int c = gcell_of_[id];
  if (c < 0) return;
  const AnchorNode& a = node_[id];
  if (a.prev >= 0) node_[a.prev].next = a.next;
  else head_[c] = a.next;
  if (a.next >= 0) node_[a.next].prev = a.prev;
  gcell_of_[id] = -1;
}

template <class F>
void ProximityRecorder::for_each_anchor_within(double x, double y, double z, double radius, F&& f) const {
  // Calls f(j) for every body whose anchor lies within `radius` [m] of (x, y, z), mean-relative. Only the
  // cells that meet that ball are visited: per axis, the distance to a cell's interval, the first and last
  // cells extending to infinity (they hold the clamped anchors), so a skipped cell holds none.
  const double p[3] = {x, y, z};
  const auto& lo0 = grid_.lo_m();
  const auto& n = grid_.dims();
  const double cell = grid_.cell_m();
  int c0[3];
  double d2[3][8];  // per axis: squared distance [m^2] to the visited cells (at most 8 per axis)
  int nc[3];
  for (int a = 0; a < 3; ++a) {
    const double lo = (p[a] - radius - lo0[a]) / cell, hi = (p[a] + radius - lo0[a]) / cell;
    c0[a] = static_cast<int>(std::clamp(std::floor(lo), 0.0, n[a] - 1.0));
    const int c1 = static_cast<int>(std::clamp(std::floor(hi), 0.0, n[a] - 1.0));
    nc[a] = c1 - c0[a] + 1;  // cells are at least the largest radius: at most 3 (4 with rounding) per axis
    if (nc[a] > 8) throw std::logic_error("proximity log: search radius above the anchor cells' edge");
    for (int k = 0; k < nc[a]; ++k) {
      const int c = c0[a] + k;
      const double clo = c == 0 ? -kInf : lo0[a] + c * cell, chi = c == n[a] - 1 ? kInf : lo0[a] + (c + 1) * cell;
      const double d = std::max({0.0, clo - p[a], p[a] - chi});
      d2[a][k] = d * d;
    }
  }
  const double r2 = radius * radius;
  for (int kz = 0; kz < nc[2]; ++kz)
    for (int ky = 0; ky < nc[1]; ++ky) {
      const double ryz = d2[2][kz] + d2[1][ky];
      if (ryz > r2) continue;
      const int row = ((c0[2] + kz) * n[1] + c0[1] + ky) * n[0] + c0[0];
      for (int kx = 0; kx < nc[0]; ++kx) {
        if (ryz + d2[0][kx] > r2) continue;
        for (int j = head_[row + kx]; j >= 0;) {
          const AnchorNode& a = node_[j];
          const double ex = a.x - x, ey = a.y - y, ez = a.z - z;
          if (ex * ex + ey * ey + ez * ez <= r2) f(j);
          j = a.next;
        }
      }
    }
}

void ProximityRecorder::add_pair(int a, int b) {
  const auto p = static_cast<std::int32_t>(ci_.size());
  ci_.push_back(std::min(a, b)), cj_.push_back(std::max(a, b));
  k0_.push_back(static_cast<std::uint8_t>(d_.size()));  // out of range at the previous step
  start_.insert(start_.end(), d_.size(), 0);
  pairs_of_[a].push_back(p);
  pairs_of_[b].push_back(p);
}

void ProximityRecorder::remove_pair(std::size_t p) {
  auto erase = [&](int body, std::size_t idx) {
    auto& v = pairs_of_[body];
    auto it = std::find(v.begin(), v.end(), static_cast<std::int32_t>(idx));
    *it = v.back();
    v.pop_back();
  };
  auto rename = [&](int body, std::size_t from, std::size_t to) {
    auto& v = pairs_of_[body];
    *std::find(v.begin(), v.end(), static_cast<std::int32_t>(from)) = static_cast<std::int32_t>(to);
  };
  erase(ci_[p], p), erase(cj_[p], p);
  const std::size_t last = ci_.size() - 1, K = d_.size();
  if (p != last) {  // the last pair takes the freed slot
    rename(ci_[last], last, p), rename(cj_[last], last, p);
    ci_[p] = ci_[last], cj_[p] = cj_[last], k0_[p] = k0_[last];
    std::copy(start_.begin() + last * K, start_.begin() + (last + 1) * K, start_.begin() + p * K);
  }
  ci_.pop_back(), cj_.pop_back(), k0_.pop_back();
  start_.resize(last * K);
}

void ProximityRecorder::full_build(long step) {
  // Candidate pairs: centre distance <= 2 r + d_max + skin [m]; every anchor at its body's position.
  const double reach = 2 * r_ + d_.back() + skin_, reach2 = reach * reach;
  const std::size_t K = d_.size();
  std::fill(head_.begin(), head_.end(), -1);
  for (int id = 0; id < n_; ++id) {
    AnchorNode& a = node_[id];
    a.x = px_[id] - shift_[0], a.y = py_[id] - shift_[1], a.z = pz_[id] - shift_[2];
    grid_insert(id, grid_.cell_at(a.x, a.y, a.z));
  }
  // the open state carried over (the open pairs a checkpoint loaded), by pair
  std::vector<std::int32_t> oi, oj;
  std::vector<std::uint8_t> ok;
  std::vector<std::int64_t> os;
  for (std::size_t p = 0; p < ci_.size(); ++p) {
    if (k0_[p] == K) continue;
    oi.push_back(ci_[p]), oj.push_back(cj_[p]), ok.push_back(k0_[p]);
    os.insert(os.end(), start_.begin() + p * K, start_.begin() + (p + 1) * K);
  }
  std::unordered_map<std::uint64_t, std::size_t> open;
  for (std::size_t q = 0; q < oi.size(); ++q)
    open.emplace((static_cast<std::uint64_t>(oi[q]) << 32) | static_cast<std::uint32_t>(oj[q]), q);
  std::vector<char> carried(oi.size(), 0);
  ci_.clear(), cj_.clear(), k0_.clear(), start_.clear();
  for (auto& v : pairs_of_) v.clear();
  auto take_open = [&](std::size_t q) {
    k0_.back() = ok[q];
    std::copy(os.begin() + q * K, os.begin() + (q + 1) * K, start_.end() - K);
    carried[q] = 1;
  };
  for (int i = 0; i < n_; ++i) {
    // anchors are the positions here, so the anchors within reach (and a hair) hold every pair
    for_each_anchor_within(node_[i].x, node_[i].y, node_[i].z, reach * (1 + 1e-9) + 1e-12, [&](int j) {
      if (j <= i) return;
      const double ex = px_[i] - px_[j], ey = py_[i] - py_[j], ez = pz_[i] - pz_[j];
      if (!(ex * ex + ey * ey + ez * ez <= reach2)) return;
      add_pair(i, j);
      if (!open.empty()) {
        auto it = open.find((static_cast<std::uint64_t>(i) << 32) | static_cast<std::uint32_t>(j));
        if (it != open.end()) take_open(it->second);
      }
    });
  }
  // an open pair now beyond the reach (it jumped out of range within one step) stays until the check
  // below closes its intervals
  for (std::size_t q = 0; q < oi.size(); ++q)
    if (!carried[q]) add_pair(oi[q], oj[q]), take_open(q);
  for (std::size_t p = 0; p < ci_.size(); ++p) check_pair(p, step);  // every pair, exactly, at this step
  built_ = true;
  ++builds_;
}

void ProximityRecorder::reanchor(int i) {
  // Body i is anchored where it is now. Its pairs beyond rs = 2 r + d_max + 1.5 skin are dropped and every
  // body within rs added: then a pair left out cannot come within 2 r + d_max before one of the two moves
  // half a skin from its anchor (the other is within half a skin of its anchor, and was at the last
  // re-anchoring of i). Anchors are within half a skin of their bodies, so the anchors within rs + half a
  // skin of i hold every body within rs; a body not yet re-anchored this step may be farther from its
  // anchor, but its own re-anchoring finds i.
  const double rs = 2 * r_ + d_.back() + 1.5 * skin_ + 1e-9, rs2 = rs * rs;  // [m], 1 nm above rounding
  const std::size_t K = d_.size();
  AnchorNode& an = node_[i];
  an.x = px_[i] - shift_[0], an.y = py_[i] - shift_[1], an.z = pz_[i] - shift_[2];
  const int c = grid_.cell_at(an.x, an.y, an.z);
  if (c != gcell_of_[i]) grid_remove(i), grid_insert(i, c);
  ++anchors_;
  ++stamp_;
  mark_[i] = stamp_;
  auto dist2 = [&](int j) {
    const double ex = px_[i] - px_[j], ey = py_[i] - py_[j], ez = pz_[i] - pz_[j];
    return ex * ex + ey * ey + ez * ez;
  };
  std::vector<std::size_t>& drop = drop_scratch_;
  drop.clear();
  for (std::int32_t p : pairs_of_[i]) {
    const int j = ci_[p] == i ? cj_[p] : ci_[p];
    mark_[j] = stamp_;
    if (k0_[p] == K && dist2(j) > rs2) drop.push_back(static_cast<std::size_t>(p));  // out of range, far
  }
  std::sort(drop.begin(), drop.end(), std::greater<>());  // highest first: the slots moved are never pending
  for (std::size_t p : drop) remove_pair(p);
  drops_ += static_cast<long>(drop.size());
  for_each_anchor_within(an.x, an.y, an.z, (rs + 0.5 * skin_) * (1 + 1e-9), [&](int j) {
    if (mark_[j] != stamp_ && dist2(j) <= rs2) add_pair(i, j);
  });
}

void ProximityRecorder::check_pair(std::size_t p, long st) {
  ++pair_checks_;
  const std::size_t K = d_.size();
  const double two_r = 2 * r_;
  const int i = ci_[p], j = cj_[p];
  const double ex = px_[i] - px_[j], ey = py_[i] - py_[j], ez = pz_[i] - pz_[j];
  const double s2 = ex * ex + ey * ey + ez * ez;  // [m^2]
  std::size_t k;
  if (s2 > out2_[K - 1]) {
    k = K;
  } else if (s2 < in2_[0]) {
    k = 0;
  } else {
    const double gap = std::sqrt(s2) - two_r;  // surface gap [m], as the online check computes it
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
}

// The worker thread and its queue of position sets (by id) [m].
struct ProximityRecorder::Async {
  struct Slot {
    long step = 0;
    std::vector<double> x, y, z;
  };
  std::vector<Slot> ring;
  std::size_t produced = 0, consumed = 0;  // slots handed over and slots recorded (both ever increasing)
  bool stop = false;
  std::exception_ptr failure;
  std::mutex mu;
  std::condition_variable cv;
  std::thread thread;
};

ProximityRecorder::~ProximityRecorder() {
  if (!async_) return;
  {
    std::lock_guard<std::mutex> lk(async_->mu);
    async_->stop = true;
  }
  async_->cv.notify_all();
  async_->thread.join();
}

void ProximityRecorder::set_own_thread(bool on, std::size_t queue_steps) {
  if (on == (async_ != nullptr)) return;
  if (!on) {
    drain();  // rethrows a failure of the thread (which then stays, and stops with the recorder)
    {
      std::lock_guard<std::mutex> lk(async_->mu);
      async_->stop = true;
    }
    async_->cv.notify_all();
    async_->thread.join();
    async_.reset();
    return;
  }
  auto made = std::make_unique<Async>();  // published only once its thread runs
  made->ring.resize(std::max<std::size_t>(2, queue_steps));
  for (auto& sl : made->ring) sl.x.resize(n_), sl.y.resize(n_), sl.z.resize(n_);
  Async* ap = made.get();
  made->thread = std::thread([this, ap] {
    Async& a = *ap;
    for (;;) {
      std::size_t k;
      {
        std::unique_lock<std::mutex> lk(a.mu);
        a.cv.wait(lk, [&] { return a.consumed < a.produced || a.stop; });
        if (a.consumed == a.produced) return;  // stopped with nothing queued
        k = a.consumed % a.ring.size();
      }
      Async::Slot& sl = a.ring[k];
      try {
        px_.swap(sl.x), py_.swap(sl.y), pz_.swap(sl.z);  // the slot keeps the previous buffers
        if (!a.failure) record(sl.step);  // (only this thread sets the failure)
      } catch (...) {
        std::lock_guard<std::mutex> lk(a.mu);
        a.failure = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lk(a.mu);
        ++a.consumed;
      }
      a.cv.notify_all();
    }
  });
  async_ = std::move(made);
}

void ProximityRecorder::drain() const {
  if (!async_) return;
  Async& a = *async_;
  std::unique_lock<std::mutex> lk(a.mu);
  a.cv.wait(lk, [&] { return a.consumed == a.produced; });
  if (a.failure) std::rethrow_exception(a.failure);
}

void ProximityRecorder::after_step(const Simulation& sim) {
  const long st = sim.step_index();
  const auto X = sim.x(), Y = sim.y(), Z = sim.z();
  if (!async_) {
    for (int id = 0; id < n_; ++id) px_[id] = X[id];
    for (int id = 0; id < n_; ++id) py_[id] = Y[id];
    for (int id = 0; id < n_; ++id) pz_[id] = Z[id];
    record(st);
    return;
  }
  Async& a = *async_;
  std::size_t k;
  {
    std::unique_lock<std::mutex> lk(a.mu);
    a.cv.wait(lk, [&] { return a.produced - a.consumed < a.ring.size() || a.failure; });
    if (a.failure) std::rethrow_exception(a.failure);
    k = a.produced % a.ring.size();
  }
  Async::Slot& sl = a.ring[k];  // free: the worker is past it
  sl.step = st;
  for (int id = 0; id < n_; ++id) sl.x[id] = X[id];
  for (int id = 0; id < n_; ++id) sl.y[id] = Y[id];
  for (int id = 0; id < n_; ++id) sl.z[id] = Z[id];
  {
    std::lock_guard<std::mutex> lk(a.mu);
    ++a.produced;
  }
  a.cv.notify_all();
}

void ProximityRecorder::record(long st) {
  // The powder's mean position [m]: pair distances do not change under a common translation, and the
  // granular body travels between the bases as a whole, so anchors are relative to it.
  using TimeClock = std::chrono::steady_clock;
  const auto t0 = timing_ ? TimeClock::now() : TimeClock::time_point{};
  auto lap = [&, last = t0](double& into) mutable {  // adds the time since the last lap to `into` [s]
    if (!timing_) return;
    const auto now = TimeClock::now();
    into += std::chrono::duration<double>(now - last).count();
    last = now;
  };
  double tx = 0, ty = 0, tz = 0;
  for (int id = 0; id < n_; ++id) tx += px_[id], ty += py_[id], tz += pz_[id];
  shift_ = {tx / n_, ty / n_, tz / n_};
  if (!std::isfinite(shift_[0] + shift_[1] + shift_[2]))  // the engine stops on a non-finite state first
    throw std::runtime_error("proximity log: a position is not finite at step " + std::to_string(st));
  if (!built_) {
    full_build(st);
    return;
  }
  // Bodies past half a skin from their anchor (relative to the mean position) are re-anchored.
  const double lim2 = 0.25 * skin_ * skin_;  // [m^2]
  std::vector<int>& fast = fast_scratch_;
  fast.clear();
  for (int id = 0; id < n_; ++id) {
    const AnchorNode& a = node_[id];
    const double ex = px_[id] - shift_[0] - a.x, ey = py_[id] - shift_[1] - a.y, ez = pz_[id] - shift_[2] - a.z;
    if (!(ex * ex + ey * ey + ez * ez <= lim2)) fast.push_back(id);
  }
  lap(times_.mean_and_scan_s);
  for (int id : fast) reanchor(id);
  lap(times_.reanchor_s);
  // Every candidate pair against the band of its level; only pairs outside it are checked exactly (a
  // first pass over plain arrays collects them).
  std::vector<std::uint32_t>& due = due_scratch_;
  due.resize(ci_.size());
  std::size_t nd = 0;
  {
    const std::size_t P = ci_.size();
    const std::int32_t* __restrict ci = ci_.data();
    const std::int32_t* __restrict cj = cj_.data();
    const std::uint8_t* __restrict k0 = k0_.data();
    const double* __restrict x = px_.data();
    const double* __restrict y = py_.data();
    const double* __restrict z = pz_.data();
    const double* __restrict lo = band_lo_.data();
    const double* __restrict hi = band_hi_.data();
    std::uint32_t* __restrict out = due.data();
    for (std::size_t p = 0; p < P; ++p) {
      const int i = ci[p], j = cj[p];
      const double ex = x[i] - x[j], ey = y[i] - y[j], ez = z[i] - z[j];
      const double s2 = ex * ex + ey * ey + ez * ez;  // [m^2]
      const int k = k0[p];
      out[nd] = static_cast<std::uint32_t>(p);
      nd += !(lo[k] < s2 && s2 < hi[k]);
    }
  }
  lap(times_.band_s);
  for (std::size_t q = 0; q < nd; ++q) check_pair(due[q], st);
  lap(times_.exact_s);
  times_.steps += timing_ ? 1 : 0;
}

std::vector<ProximityInterval> ProximityRecorder::intervals(std::size_t k, long last_step) const {
  std::vector<ProximityInterval> out;
  for_each_interval(k, last_step, [&](const ProximityInterval& v) { out.push_back(v); });
  return out;
}

std::size_t ProximityRecorder::interval_count() const {
  drain();
  std::size_t n = 0;
  for (const auto& c : closed_) n += c.size();
  for (std::size_t p = 0; p < ci_.size(); ++p) n += d_.size() - k0_[p];
  return n;
}

void ProximityRecorder::save(ByteWriter& w) const {
  drain();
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
    for (std::size_t q = 0; q < K; ++q) os.push_back(q >= k0_[p] ? start_[p * K + q] : 0);  // only the open ones: no history
  }
  w.vec(oi), w.vec(oj), w.vec(ok), w.vec(os);
}

void ProximityRecorder::load(ByteReader& r) {
  drain();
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
  for (std::size_t p = 0; p < oi.size(); ++p) {
    if (oi[p] < 0 || oj[p] <= oi[p] || oj[p] >= n_ || ok[p] >= K) r.fail("open proximity pair out of range");
    for (std::size_t q = ok[p]; q < K; ++q)
      if (os[p * K + q] < 0) r.fail("open proximity interval starts before step 0");
  }
  {
    std::vector<std::uint64_t> keys(oi.size());
    for (std::size_t p = 0; p < oi.size(); ++p) keys[p] = (static_cast<std::uint64_t>(oi[p]) << 32) | static_cast<std::uint32_t>(oj[p]);
    std::sort(keys.begin(), keys.end());
    if (std::adjacent_find(keys.begin(), keys.end()) != keys.end()) r.fail("open proximity pair listed twice");
  }
  // the open pairs are the candidate list until the first step's full build merges them into a new one
  ci_ = std::move(oi), cj_ = std::move(oj), k0_ = std::move(ok), start_ = std::move(os);
  for (auto& v : pairs_of_) v.clear();
  for (std::size_t p = 0; p < ci_.size(); ++p) {
    pairs_of_[ci_[p]].push_back(static_cast<std::int32_t>(p));
    pairs_of_[cj_[p]].push_back(static_cast<std::int32_t>(p));
  }
  built_ = false;
}

}  // namespace millviz
