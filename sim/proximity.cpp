#include "proximity.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace millviz {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr long kMaxCells = 1L << 22;  // build-grid cells beyond which the cells grow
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
  kx_.assign(n_, 0.0), ky_.assign(n_, 0.0), kz_.assign(n_, 0.0);
  cell_scratch_.assign(n_, 0);
  sx_.resize(n_), sy_.resize(n_), sz_.resize(n_);
  mark_.assign(n_, 0);
  mark_pair_.assign(n_, -1);
  // The build's grid: cells of at least the reach 2 r + d_max + skin [m] over the vial (centred on the
  // origin, bases at x = -+hx, radius hr), so a pair within reach lies in cells at most one apart.
  const double reach = two_r + d_.back() + skin_;  // [m]
  grid_ = CellGrid::covering({-hx_, -hr_, -hr_}, {hx_, hr_, hr_}, reach, kMaxCells);
}

void ProximityRecorder::build() {
  // Candidate pairs: centre distance <= 2 r + d_max + skin (a relative 1e-9 above, for rounding) [m], from
  // a sweep of the grid; each body's position relative to the mean is kept. The old list's open pairs
  // (in range of a threshold at the previous step, or loaded from a checkpoint) keep their state.
  const double reach = (2 * r_ + d_.back() + skin_) * (1 + 1e-9), reach2 = reach * reach;  // [m], [m^2]
  for (int id = 0; id < n_; ++id) kx_[id] = px_[id] - shift_[0], ky_[id] = py_[id] - shift_[1], kz_[id] = pz_[id] - shift_[2];
  const std::size_t no = index_open_pairs();
  sort_bodies_by_cell();
  const std::size_t carried = sweep(reach2);
  if (carried < no) keep_jumped_pairs();
  adopt_found_pairs();
  built_ = true;
  ++builds_;
}

std::size_t ProximityRecorder::index_open_pairs() {
  const std::size_t K = d_.size();
  // The old list's open pairs, by body (both ends).
  const std::size_t P = ci_.size();
  std::vector<std::uint32_t>& open = open_scratch_;  // first collected without branches, then by body
  open.resize(P);
  std::size_t no = 0;
  for (std::size_t p = 0; p < P; ++p) {
    open[no] = static_cast<std::uint32_t>(p);
    no += k0_[p] < K;
  }
  open_head_.assign(static_cast<std::size_t>(n_) + 1, 0);
  for (std::size_t e = 0; e < no; ++e) ++open_head_[ci_[open[e]] + 1], ++open_head_[cj_[open[e]] + 1];
  for (int i = 0; i < n_; ++i) open_head_[i + 1] += open_head_[i];
  open_other_.resize(static_cast<std::size_t>(open_head_[n_]));
  open_pair_.resize(open_other_.size());
  open_fill_.assign(open_head_.begin(), open_head_.end() - 1);
  for (std::size_t e = 0; e < no; ++e) {
    const std::size_t p = open[e];
    const int i = ci_[p], j = cj_[p];
    open_other_[open_fill_[i]] = j, open_pair_[open_fill_[i]++] = static_cast<std::int32_t>(p);
    open_other_[open_fill_[j]] = i, open_pair_[open_fill_[j]++] = static_cast<std::int32_t>(p);
  }
  return no;
}

void ProximityRecorder::sort_bodies_by_cell() {
  // Bodies in cell order, their positions copied in that order.
  for (int id = 0; id < n_; ++id) cell_scratch_[id] = grid_.place(px_[id], py_[id], pz_[id]).cell;
  grid_.sort(cell_scratch_);
  const std::vector<int>& order = grid_.order();
  for (int k = 0; k < n_; ++k) sx_[k] = px_[order[k]], sy_[k] = py_[order[k]], sz_[k] = pz_[order[k]];
}

std::size_t ProximityRecorder::sweep(double reach2) {
  // The sweep: each pair once, found from the body that comes first in the cell order.
  const std::vector<int>& order = grid_.order();
  found_.clear();
  std::size_t carried = 0;  // open pairs of the old list found again
  hits_.resize(static_cast<std::size_t>(n_));
  const double* __restrict X = sx_.data();
  const double* __restrict Y = sy_.data();
  const double* __restrict Z = sz_.data();
  int* __restrict hit = hits_.data();
  const auto& dims = grid_.dims();
  const int nx = dims[0], ny = dims[1], nz = dims[2];
  for (int k = 0; k < n_; ++k) {
    const int a = order[k];
    const double xa = X[k], ya = Y[k], za = Z[k];
    int nh = 0;
    auto visit = [&](int m0, int m1) {  // the places [m0, m1) of the cell order within reach, into hit[]
      for (int m = m0; m < m1; ++m) {
        const double ex = xa - X[m], ey = ya - Y[m], ez = za - Z[m];
        hit[nh] = m;
        nh += ex * ex + ey * ey + ez * ez <= reach2;
      }
    };
    // The bodies after a in its cell and the next cell along x, then the rows of cells after a's row (x
    // fastest, then y, then z): half of the 3 x 3 x 3 cells around a's cell, a cell being at least the reach.
    const long c = cell_scratch_[a];
    const int cx = static_cast<int>(c % nx), cy = static_cast<int>((c / nx) % ny), cz = static_cast<int>(c / (static_cast<long>(nx) * ny));
    const int x0 = std::max(cx - 1, 0), x1 = std::min(cx + 1, nx - 1);
    visit(k + 1, grid_.cell_start(grid_.index(x1, cy, cz) + 1));
    if (cy + 1 < ny) visit(grid_.cell_start(grid_.index(x0, cy + 1, cz)), grid_.cell_start(grid_.index(x1, cy + 1, cz) + 1));
    if (cz + 1 < nz)
      for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, ny - 1); ++y)
        visit(grid_.cell_start(grid_.index(x0, y, cz + 1)), grid_.cell_start(grid_.index(x1, y, cz + 1) + 1));
    if (nh == 0) continue;
    ++stamp_;  // a's open pairs of the old list, marked on their other bodies
    for (std::int64_t e = open_head_[a]; e < open_head_[a + 1]; ++e) mark_[open_other_[e]] = stamp_, mark_pair_[open_other_[e]] = open_pair_[e];
    for (int h = 0; h < nh; ++h) {
      const int b = order[hit[h]];
      const bool was_open = mark_[b] == stamp_;
      carried += was_open;
      found_.push_back({std::min(a, b), std::max(a, b), was_open ? mark_pair_[b] : -1});
    }
  }
  return carried;
}

void ProximityRecorder::keep_jumped_pairs() {
  // An open pair now beyond the reach (it jumped out of range within one step) stays until the band
  // check of this step closes its intervals. (Rare: looked for only when some open pair was not found.)
  const std::size_t K = d_.size(), P = ci_.size();
  carried_.assign(P, 0);
  for (const Found& f : found_)
    if (f.old >= 0) carried_[static_cast<std::size_t>(f.old)] = 1;
  for (std::size_t q = 0; q < P; ++q)
    if (k0_[q] != K && !carried_[q]) found_.push_back({ci_[q], cj_[q], static_cast<std::int32_t>(q)});
}

void ProximityRecorder::adopt_found_pairs() {
  const std::size_t K = d_.size();
  // The new list, in the buffers of the one before it.
  const std::size_t Q = found_.size();
  next_i_.resize(Q), next_j_.resize(Q), next_k0_.resize(Q), next_start_.resize(Q * K);
  for (std::size_t p = 0; p < Q; ++p) {
    const Found& f = found_[p];
    next_i_[p] = f.i, next_j_[p] = f.j;
    if (f.old >= 0) {  // its level and the starts of its open intervals go on
      const std::size_t q = static_cast<std::size_t>(f.old);
      next_k0_[p] = k0_[q];
      for (std::size_t t = k0_[q]; t < K; ++t) next_start_[p * K + t] = start_[q * K + t];
    } else {
      next_k0_[p] = static_cast<std::uint8_t>(K);  // out of range at the previous step (no start is read)
    }
  }
  ci_.swap(next_i_), cj_.swap(next_j_), k0_.swap(next_k0_), start_.swap(next_start_);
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

bool ProximityRecorder::past_half_skin() const {
  const double lim2 = 0.25 * skin_ * skin_;  // [m^2]
  const double sx = shift_[0], sy = shift_[1], sz = shift_[2];
  int past = 0;
  for (int id = 0; id < n_; ++id) {
    const double ex = px_[id] - sx - kx_[id], ey = py_[id] - sy - ky_[id], ez = pz_[id] - sz - kz_[id];
    past |= !(ex * ex + ey * ey + ez * ez <= lim2);
  }
  return past != 0;
}

std::size_t ProximityRecorder::collect_due() {
  // Every candidate pair against the band of its level; only pairs outside it are checked exactly (a
  // first pass over plain arrays collects them into due_scratch_).
  std::vector<std::uint32_t>& due = due_scratch_;
  due.resize(ci_.size());
  std::size_t nd = 0;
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
  return nd;
}

void ProximityRecorder::record(long st) {
  // The powder's mean position [m]: pair distances do not change under a common translation, and the
  // granular body travels between the bases as a whole, so the kept positions are relative to it.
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
  // The list is built again once a body is past half a skin from its kept position (relative to the mean).
  const bool again = !built_ || past_half_skin();
  lap(times_.mean_and_scan_s);
  if (again) build();
  lap(times_.build_s);
  const std::size_t nd = collect_due();
  lap(times_.band_s);
  for (std::size_t q = 0; q < nd; ++q) check_pair(due_scratch_[q], st);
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
  // the open pairs are the candidate list until the first step's build merges them into a new one
  ci_ = std::move(oi), cj_ = std::move(oj), k0_ = std::move(ok), start_ = std::move(os);
  built_ = false;
}

}  // namespace millviz
