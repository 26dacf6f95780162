// The claims module's measurements on hand-built data with known answers (validation/measures.h,
// validation/claims.h): each test fails on the definition the claims issue replaced.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "constants.h"
#include "claims.h"
#include "contact.h"
#include "measures.h"
#include "observers.h"
#include "simulation.h"
#include "stats.h"
#include "test_util.h"

namespace millviz {
namespace {

// A ball bouncing between the bases with one rebound on each base per arrival: per swing (T = 1 s) it
// arrives at base- and base+ once each, and rebounds once on base+ (a second, slower contact).
std::vector<WallImpact> bouncing_ball(int swings) {
  std::vector<WallImpact> v;
  for (int s = 0; s < swings; ++s) {
    v.push_back({s + 0.10, 0, 2.0, 1.2, 1, 0.4});
    v.push_back({s + 0.55, 1, 2.0, 1.2, 1, 0.4});
    v.push_back({s + 0.60, 1, 0.8, 0.5, 0.2, 0.1});  // rebound on the same base, above 0.5 m/s
    v.push_back({s + 0.70, 2, 3.0, 2.0, 1, 0.5});    // the lateral wall: never a main impact
  }
  return v;
}

TEST(Claims, MainImpactsCountAlternationsNotRebounds) {
  const auto im = bouncing_ball(10);
  EXPECT_EQ(main_impacts_alternations(im, 0.0), 20);  // two per swing: the paper's "two main impacts per cycle"
  EXPECT_EQ(main_impacts_crossings(im, 0.0), 30);     // every crossing of 0.5 m/s: three per swing
  EXPECT_EQ(main_impacts_alternations(im, 5.0), 10);  // only after relaxation (t >= 5 s)
  EXPECT_FALSE(is_main_impact({1.0, 2, 3.0, 2.0, 1, 1}, 0.0));  // lateral
  EXPECT_FALSE(is_main_impact({1.0, 0, 0.49, 0.2, 1, 1}, 0.0));  // too slow
  EXPECT_TRUE(is_main_impact({1.0, 1, 0.5, 0.2, 1, 1}, 0.0));
}

TEST(Claims, OneWallEncoding) {
  for (int w = 0; w < 3; ++w) EXPECT_EQ(wall_index(wall_name(w)), w);
  EXPECT_TRUE(is_base(0) && is_base(1) && !is_base(2));
  EXPECT_THROW(wall_index("top"), std::runtime_error);
}

// A linear spring-dashpot collision of the ball with a wall (m_eff = m), integrated by hand with a small
// step, with a tangential velocity the normal force does not change: the normal-velocity restitution is
// the analytic e of the parameters; the kinetic-energy one mixes in the tangential motion.
TEST(Claims, RestitutionFromTheNormalVelocityOfAHandIntegratedCollision) {
  const double kappa = 4.14e6, gamma = 55.452, m = 0.008;  // [kg/s^2], [kg/s], [kg]: the paper's wall set, the 8 g ball
  const double vn0 = 2.0, vt = 1.5, dt = 1e-9;             // [m/s], [m/s], [s]
  double eps = 0, v = vn0;                                 // overlap [m] and its rate [m/s]
  do {  // semi-implicit Euler on m eps'' = -kappa eps - gamma eps' (Eq. 1), until the overlap ends
    v += dt * (-kappa * eps - gamma * v) / m;
    eps += dt * v;
  } while (eps > 0);
  const double vn1 = -v;
  const double e_analytic = analyse_contact(kappa, gamma, m, 5e-6).restitution;
  EXPECT_NEAR(e_analytic, 0.616, 0.001);  // docs/model.md: the printed set gives 0.616 at m_eff = m, 0.5 at m/2
  EXPECT_NEAR(analyse_contact(kappa, gamma, 0.5 * m, 5e-6).restitution, 0.5, 0.001);
  const double ke0 = 0.5 * m * (vn0 * vn0 + vt * vt), ke1 = 0.5 * m * (vn1 * vn1 + vt * vt);
  const std::vector<WallImpact> im = {{1.0, 0, vn0, vn1, ke0, ke1}};
  const auto en = restitution_normal(im, 0.0), ee = restitution_energy(im, 0.0);
  ASSERT_EQ(en.size(), 1u);
  EXPECT_NEAR(en[0], e_analytic, 1e-3);
  EXPECT_GT(ee[0], e_analytic + 0.1);  // sqrt(KE ratio) with tangential motion is not the restitution
}

// Ignitions in bursts at a known phase, 0.16 of a half swing after each inversion (T = 0.1 s).
TEST(Claims, BurstAtAKnownPhase) {
  const double half = 0.05;
  std::vector<double> t;
  for (int j = 4; j < 40; ++j)
    for (int q = 0; q < 5; ++q) t.push_back(j * half + 0.16 * half + 1e-5 * q);
  t.push_back(0.123456);  // the first ignition, placed by the ignition rule: skipped
  const auto h = phase_histogram(t, half, 20, 0.123456);
  long all = 0;
  for (long c : h) all += c;
  EXPECT_EQ(all, 36 * 5);
  EXPECT_NEAR(peak_phase(h), 0.175, 1e-12);  // the bin [0.15, 0.20)
  EXPECT_DOUBLE_EQ(share_in_phase_window(t, half, -0.1, 0.3, 0.123456), 1.0);  // the window after the reversal holds them all
  EXPECT_DOUBLE_EQ(share_in_phase_window(t, half, -0.1, 0.1, 0.123456), 0.0);  // +-10 % of the inversion holds none
  // a window reaching back before the inversion: phase 0.95 is 0.05 before the next inversion
  EXPECT_DOUBLE_EQ(share_in_phase_window({0.95 * half, 1.95 * half}, half, -0.1, 0.3, kNaN), 1.0);
  EXPECT_NEAR(half_swing_phase(3.25 * half, half), 0.25, 1e-12);
}

TEST(Claims, PhaseMeanFoldsEveryHalfSwing) {
  const double half = 0.05;
  std::vector<double> t, v;
  for (int q = 0; q < 4000; ++q) {  // extent = 10 + phase (a saw over each half swing), every 0.1 ms
    t.push_back(q * 1e-4);
    v.push_back(10 + half_swing_phase(t.back(), half));
  }
  EXPECT_NEAR(phase_mean(t, v, half, 0.1, 0.75, 0.05), 10.75, 0.01);
  EXPECT_NEAR(phase_mean(t, v, half, 0.1, 1.25, 0.05), 10.25, 0.01);  // 1.25 folds to 0.25
  EXPECT_TRUE(std::isnan(phase_mean(t, v, half, 1.0, 0.5, 0.05)));   // no sample after t_from
}

// The intervals over seeds: type-7 quantiles (Hyndman and Fan; R's default) on hand values.
TEST(Claims, QuantilesOnHandValues) {
  const std::vector<double> v = {4, 1, kNaN, 3, 2};  // NaN is not a value
  EXPECT_DOUBLE_EQ(quantile(v, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile(v, 0.025), 1.075);  // h = 3 * 0.025 = 0.075: 1 + 0.075 (2 - 1)
  EXPECT_DOUBLE_EQ(quantile(v, 0.975), 3.925);
  EXPECT_DOUBLE_EQ(quantile(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile(v, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(quantile({7.0}, 0.975), 7.0);
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
  std::vector<double> w = v;
  EXPECT_DOUBLE_EQ(quantile_select(w, 0.975), 3.925);
}

TEST(Claims, MedianCountsUnreachedAsLater) {
  EXPECT_DOUBLE_EQ(median_with_unreached({0.3, 0.1, kNaN, 0.2}), 0.25);  // sorted 0.1 0.2 0.3 inf
  EXPECT_TRUE(std::isnan(median_with_unreached({0.1, kNaN, kNaN, 0.2})));  // half never reach it
  EXPECT_DOUBLE_EQ(median_with_unreached({0.2, 0.1, 0.3}), 0.2);
}

// Particles placed at known surface gaps from the walls (the compactness observer, compactness.csv).
TEST(Claims, WallFractionsOfParticlesAtKnownGaps) {
  const Scene s = test::scene_from("[charge]\nparticle_count = 4\n" + std::string(test::kVialAtRest));
  SimOptions o;
  Simulation sim(s, o);
  const double d = s.particle_diameter_m, r = s.particle_radius_m(), H = s.half_length_m();
  sim.set_body(0, {H - r + 0.1 * d, 0, 0}, {});  // overlapping the base by 0.1 d: in contact
  sim.set_body(1, {H - r - 0.5 * d, 0, 0}, {});  // gap 0.5 d
  sim.set_body(2, {-(H - r - 1.5 * d), 0, 0}, {});  // gap 1.5 d, the other base
  sim.set_body(3, {0, s.vial_radius_m - r - 3 * d, 0}, {});  // gap 3 d to the lateral wall
  sim.set_body(-1, {0, 0, 0}, {});
  sim.refresh();
  const Compactness c = compactness(s, sim);
  EXPECT_DOUBLE_EQ(c.wall_contact_fraction, 0.25);
  EXPECT_DOUBLE_EQ(c.near_wall_fraction, 0.5);
  EXPECT_DOUBLE_EQ(c.near_wall2_fraction, 0.75);
}

// Hand-built records: three frequencies whose propagation after the first ignition differs slightly while
// their relaxation waits differ a lot. The nu claim measured from the first ignition is "slight"; measured
// from t = 0 it is not (the wait the claims issue found folded in).
RunRecord record(const std::string& run, int seed, double t_first, double t05) {
  RunRecord r;
  r.run = run, r.seed = seed, r.scene = load_scene(run), r.reading = r.scene.reading;
  r.t_first_s = t_first, r.t05_s = t05, r.t01_s = r.t09_s = kNaN;
  r.simulated_s = 0.4, r.ignited = 5000, r.alpha_cum_final = 1;
  return r;
}
const ClaimValue* value(const std::vector<ClaimRow>& rows, const std::string& id, bool primary) {
  for (const auto& r : rows)
    if (r.id == id)
      for (const auto& v : r.values)
        if (v.primary == primary) return &v;
  return nullptr;
}

TEST(Claims, NuEffectFromTheFirstIgnition) {
  std::vector<RunRecord> rs;
  for (int seed = 1; seed <= 3; ++seed) {
    rs.push_back(record("run16", seed, 0.175, 0.175 + 0.080));
    rs.push_back(record("run01", seed, 0.139, 0.139 + 0.075));
    rs.push_back(record("run02", seed, 0.094, 0.094 + 0.070));
  }
  const auto rows = evaluate_claims(rs);
  const ClaimValue* p = value(rows, "nu_effect", true);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->verdict, "agrees");  // 12.5 % faster at 21.6 Hz
  EXPECT_NEAR(p->value, 0.125, 1e-9);
  bool from_zero_differs = false;
  for (const auto& r : rows)
    if (r.id == "nu_effect")
      for (const auto& v : r.values)
        if (v.definition.find("from t = 0") != std::string::npos) from_zero_differs = v.verdict.rfind("differs", 0) == 0;
  EXPECT_TRUE(from_zero_differs);  // (0.255 - 0.164) / 0.255 = 36 %
}

// alpha_min's effect (docs/claims.md): |ln| of the t05 ratio from the first ignition, alpha_min 0.3 -> 0.05 at run
// 1's base against nu (runs 16, 2) and d_ig (the larger of runs 4/1 and 3/2); agrees at twice the larger.
// Times after the first ignition [s]; run 1 at 0.075 throughout.
struct Effects {
  double run16 = 0.080, run02 = 0.070, run04 = 0.090, run03 = 0.080, companion = 0;  // 0: not run
};
std::vector<ClaimRow> alpha_min_rows(const Effects& e) {
  std::vector<RunRecord> rs;
  for (int seed = 1; seed <= 3; ++seed) {
    rs.push_back(record("run16", seed, 0.175, 0.175 + e.run16));
    rs.push_back(record("run02", seed, 0.094, 0.094 + e.run02));
    rs.push_back(record("run01", seed, 0.139, 0.139 + 0.075));
    if (e.run04 > 0) rs.push_back(record("run04", seed, 0.139, 0.139 + e.run04));
    rs.push_back(record("run03", seed, 0.094, 0.094 + e.run03));
    if (e.companion > 0) {
      RunRecord c = record("run01", seed, 0.139, 0.139 + e.companion);
      c.run = "run01_alpha_min_0.05", c.scene.alpha_min = 0.05;
      rs.push_back(c);
    }
  }
  return evaluate_claims(rs);
}
const ClaimValue& alpha_min_value(const Effects& e) {
  static std::vector<ClaimRow> rows;
  rows = alpha_min_rows(e);
  const ClaimValue* v = value(rows, "alpha_min_effect", true);
  if (!v) throw std::runtime_error("no alpha_min_effect row");
  return *v;
}

TEST(Claims, AlphaMinEffectAgainstNuAndDigAtRunOnesBase) {
  // d_ig the larger (4/1: ln(0.090 / 0.075) = 0.182 against nu's ln(0.080 / 0.070) = 0.134): the threshold is
  // 2 x 0.182, a companion faster by a factor 1.2^2 = 1.44 sits on it; 1.2^1.9 just below, 1.2^2.1 just above
  const double l = std::log(1.2);
  EXPECT_EQ(alpha_min_value({.companion = 0.075 / std::exp(1.9 * l)}).verdict, "differs");
  EXPECT_EQ(alpha_min_value({.companion = 0.075 / std::exp(2.1 * l)}).verdict, "agrees");
  EXPECT_NEAR(alpha_min_value({.companion = 0.075 / std::exp(2.1 * l)}).value, 2.1, 1e-9);
  // nu the larger (ln(0.100 / 0.070) = 0.357): the same companion (0.382) now differs, at 1.07 times
  EXPECT_EQ(alpha_min_value({.run16 = 0.100, .companion = 0.075 / std::exp(2.1 * l)}).verdict, "differs");
  EXPECT_NEAR(alpha_min_value({.run16 = 0.100, .companion = 0.075 / std::exp(2.1 * l)}).value, 2.1 * l / std::log(0.100 / 0.070), 1e-9);
  // 3/2 the larger (ln(0.100 / 0.070) = 0.357 against 4/1's 0.182)
  EXPECT_EQ(alpha_min_value({.run03 = 0.100, .companion = 0.075 / std::exp(2.1 * l)}).verdict, "differs");
  EXPECT_EQ(alpha_min_value({.run03 = 0.100, .companion = 0.075 / std::exp(4.2 * l)}).verdict, "agrees");  // 4.2 l / 0.357 = 2.14
  // no companion, or run 4 missing (d_ig's effect incomplete): not shown
  EXPECT_EQ(alpha_min_value({}).verdict, "not shown");
  EXPECT_EQ(alpha_min_value({.run04 = 0, .companion = 0.010}).verdict, "not shown");
}

TEST(Claims, OneSeedGivesTheValueAndNoInterval) {
  std::vector<RunRecord> rs = {record("run01", 1, 0.139, 0.2), record("run05", 1, 0.139, 0.33), record("run09", 1, 0.139, 0.75)};
  const auto rows = evaluate_claims(rs);
  const ClaimValue* k = value(rows, "k_effect", true);
  ASSERT_NE(k, nullptr);
  EXPECT_EQ(k->verdict, "single realisation");  // the rule needs intervals over seeds
  EXPECT_TRUE(std::isnan(k->lo) && std::isnan(k->hi));
  const auto back = read_claims_json_text(claims_json(rows));
  ASSERT_EQ(back.size(), rows.size());
  EXPECT_EQ(back.front().values.front().text, rows.front().values.front().text);
}

TEST(Claims, TypicalSeedIsNearestTheMedians) {
  std::vector<RunRecord> rs;
  const double t01[] = {0.20, 0.21, 0.23, kNaN};  // seed 4 dies out in run 1: never typical
  const double t02[] = {0.16, 0.15, 0.17, 0.15};
  for (int s = 1; s <= 4; ++s) rs.push_back(record("run01", s, 0.139, t01[s - 1])), rs.push_back(record("run02", s, 0.094, t02[s - 1]));
  // medians: run01 (0.20, 0.21, 0.23, inf) -> 0.22; run02 -> 0.155; seed 2 scores 0.079, seed 1 0.127, seed 3 0.137
  EXPECT_EQ(typical_seed(rs, rs.front().reading), 2);
}

// millviz compare's test (util/stats.h) on hand-worked samples. Exact: a = {1, 2, 3, 4} below b = {5, 6, 7, 8}
// is the most extreme of the C(8, 4) = 70 splits on either side, p = 2/70. Ties: a = {1, 2}, b = {2, 3} have
// mid-ranks 1, 2.5 | 2.5, 4; of the 6 splits, 4 lie as far from the mean rank sum 5 as 3.5 does: p = 2/3,
// U = 0.5. Normal approximation: a = 0..19, b = 10..29 (40 values, 10 pairs tied): U = 50, variance
// 20 * 20 / 12 * (41 - 60 / 1560) = 1365.38..., z = (150 - 0.5) / sqrt(var), p = erfc(z / sqrt 2) = 5.2125e-05
// (worked in Python's math module, not with this code).
TEST(Compare, MannWhitneyOnHandWorkedSamples) {
  const MannWhitney t = mann_whitney({1, 2, 3, 4}, {5, 6, 7, 8});
  EXPECT_TRUE(t.exact);
  EXPECT_DOUBLE_EQ(t.u, 0);
  EXPECT_NEAR(t.p, 2.0 / 70, 1e-12);
  const MannWhitney tied = mann_whitney({1, 2}, {2, 3});
  EXPECT_DOUBLE_EQ(tied.u, 0.5);
  EXPECT_NEAR(tied.p, 2.0 / 3, 1e-12);
  std::vector<double> a, b;
  for (int i = 0; i < 20; ++i) a.push_back(i), b.push_back(i + 10);
  const MannWhitney big = mann_whitney(a, b);
  EXPECT_FALSE(big.exact);
  EXPECT_DOUBLE_EQ(big.u, 50);
  EXPECT_NEAR(big.p, 5.212549620603763e-05, 1e-15);
  // "not reached" (+inf) ranks above every reached value; NaN is dropped; identical samples give p = 1
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_NEAR(mann_whitney({inf, inf, inf, inf}, {1, 2, 3, 4}).p, 2.0 / 70, 1e-12);
  EXPECT_EQ(mann_whitney({1, kNaN, 2}, {3, 4}).n_a, 2);
  EXPECT_EQ(mann_whitney({0.2, 0.2, 0.2}, {0.2, 0.2}).p, 1.0);
  EXPECT_EQ(mann_whitney({}, {1.0}).p, 1.0);
}

// Holm (1979) at 0.05 over p = 0.01, 0.04, 0.03, 0.005: 0.005 <= 0.05/4 and 0.01 <= 0.05/3 are rejected;
// 0.03 > 0.05/2 stops the procedure, so 0.04 is not, although 0.04 < 0.05.
TEST(Compare, HolmStepsDownAndStopsAtTheFirstAcceptance) {
  const auto r = holm_reject({0.01, 0.04, 0.03, 0.005}, 0.05);
  EXPECT_EQ(r, (std::vector<bool>{true, false, false, true}));
  EXPECT_EQ(holm_reject({}, 0.05), std::vector<bool>{});
}

// The ids a study file may name (runs/study.h checks them before anything runs) are the ids the rows carry.
TEST(Claims, StudyIdsAreTheRowsIds) {
  std::vector<RunRecord> rs = {record("run01", 1, 0.139, 0.2), record("run05", 1, 0.139, 0.33), record("run09", 1, 0.139, 0.75)};
  std::vector<std::string> ids;
  for (const auto& r : evaluate_claims(rs))
    if (r.id.rfind("impacts_per_swing_", 0) != 0) ids.push_back(r.id);
  EXPECT_EQ(ids, fixed_claim_ids());
  EXPECT_TRUE(is_claim_id("impacts_per_swing_14.6"));
  EXPECT_TRUE(is_claim_id("at_walls"));
  EXPECT_FALSE(is_claim_id("impacts_per_swing_"));
  EXPECT_FALSE(is_claim_id("walls"));
}

}  // namespace
}  // namespace millviz
