// `millviz compare` (runs/compare.h).
#include "compare.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "claims.h"
#include "io.h"
#include "run.h"
#include "run_folder.h"
#include "stats.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

// One compared quantity: where it is from, and its per-seed values in A and in B.
struct Quantity {
  std::string reading, subject, quantity;  // subject: a run, or a claim's id
  std::vector<double> a, b;
};

// Per-seed columns of ensemble_runs.csv compared; a time that is not reached (empty) counts as later
// than any reached one (+inf).
const char* const kRunColumns[] = {"t_alpha_cum_0.1_s", "t_alpha_cum_0.5_s", "t_alpha_cum_0.9_s", "alpha_cum_final", "ignited",
                                   "t_first_ignition_s"};

using Samples = std::map<std::tuple<std::string, std::string, std::string>, std::vector<double>>;  // reading, run, column

Samples run_samples(const fs::path& dir) {
  const fs::path f = dir / "ensemble_runs.csv";
  if (!fs::exists(f)) throw SceneError(f.string() + ": no such file (an ensemble folder holds it: millviz ensemble or collect)");
  const CsvTable t = read_csv_table(f);
  const auto reading = t.text_column("reading"), run = t.text_column("run");
  Samples s;
  for (const char* c : kRunColumns) {
    const auto v = t.column(c);
    const bool time = std::string(c).rfind("t_", 0) == 0;
    for (std::size_t k = 0; k < v.size(); ++k)
      s[{reading[k], run[k], c}].push_back(time && std::isnan(v[k]) ? std::numeric_limits<double>::infinity() : v[k]);
  }
  return s;
}

std::vector<Quantity> quantities(const fs::path& a, const fs::path& b) {
  std::vector<Quantity> q;
  const Samples sa = run_samples(a), sb = run_samples(b);
  for (const auto& [key, va] : sa)
    if (auto it = sb.find(key); it != sb.end()) q.push_back({std::get<0>(key), std::get<1>(key), std::get<2>(key), va, it->second});
  if (!fs::exists(a / "claims.json") || !fs::exists(b / "claims.json")) return q;
  std::map<std::tuple<std::string, std::string, std::string>, const ClaimValue*> cb;
  const auto rb = read_claims_json(b / "claims.json"), ra = read_claims_json(a / "claims.json");
  for (const auto& r : rb)
    for (const auto& v : r.values) cb[{r.reading, r.id, v.definition}] = &v;
  for (const auto& r : ra)
    for (const auto& v : r.values)
      if (auto it = cb.find({r.reading, r.id, v.definition}); it != cb.end() && !v.samples.empty() && !it->second->samples.empty())
        q.push_back({r.reading, r.id, v.definition, v.samples, it->second->samples});
  return q;
}

std::string num(double v) {
  if (std::isinf(v)) return "not reached";
  if (std::isnan(v)) return "–";
  return fmt_sig(v, 4);
}

}  // namespace

int compare_command(const CompareRequest& req) {
  for (const auto& d : {req.a, req.b})
    if (!fs::is_directory(d)) throw SceneError(d.string() + ": no such folder (compare takes two ensemble folders)");
  if (!(req.alpha > 0 && req.alpha < 1)) throw SceneError("--alpha " + fmt(req.alpha) + " is out of range; accepted range: 0 < value < 1");
  const std::vector<Quantity> q = quantities(req.a, req.b);
  if (q.empty()) throw SceneError(req.a.string() + " and " + req.b.string() + " have no reading and run in common");
  std::vector<MannWhitney> tests;
  std::vector<double> p;
  for (const auto& x : q) tests.push_back(mann_whitney(x.a, x.b)), p.push_back(tests.back().p);
  const std::vector<bool> differs = holm_reject(p, req.alpha);
  std::ostringstream md, csv;
  md << "| reading | run or claim | quantity | median A | median B | B - A | seeds A, B | p (Mann-Whitney) | Holm at " << fmt(req.alpha) << " |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  csv << "reading,subject,quantity,median_a,median_b,n_a,n_b,u,p,exact,differs\n";
  int n_differ = 0;
  double p_min = 1;
  for (std::size_t k = 0; k < q.size(); ++k) {
    const double ma = quantile_with_inf(q[k].a, 0.5), mb = quantile_with_inf(q[k].b, 0.5);
    const double d = std::isfinite(ma) && std::isfinite(mb) ? mb - ma : std::numeric_limits<double>::quiet_NaN();
    n_differ += differs[k];
    p_min = std::min(p_min, p[k]);
    md << "| " << q[k].reading << " | " << q[k].subject << " | " << q[k].quantity << " | " << num(ma) << " | " << num(mb) << " | " << num(d)
       << " | " << tests[k].n_a << ", " << tests[k].n_b << " | " << fmt_sig(p[k], 3) << (tests[k].exact ? " (exact)" : "") << " | "
       << (differs[k] ? "**differs**" : "same") << " |\n";
    csv << q[k].reading << ',' << q[k].subject << ",\"" << q[k].quantity << "\"," << fmt(ma) << ',' << fmt(mb) << ',' << tests[k].n_a << ','
        << tests[k].n_b << ',' << fmt(tests[k].u) << ',' << fmt(p[k]) << ',' << (tests[k].exact ? 1 : 0) << ',' << (differs[k] ? 1 : 0) << '\n';
  }
  const std::string summary = std::to_string(q.size()) + " quantities compared (" + req.a.string() + " against " + req.b.string() +
                              "); smallest p " + fmt_sig(p_min, 3) + "; " + std::to_string(n_differ) +
                              " differ beyond the seeds' spread (Holm, family-wise " + fmt(req.alpha) + ")";
  std::fputs(md.str().c_str(), stdout);
  std::printf("\n%s\n", summary.c_str());
  if (!req.out.empty()) {
    ensure_writable_dir(req.out);
    write_file_atomic(req.out / "compare.md", "# millviz compare\n\n" + summary + ".\n\n" + md.str());
    write_file_atomic(req.out / "compare.csv", csv.str());
  }
  return n_differ > 0 ? kRuntimeFailure : kOk;
}

}  // namespace millviz
