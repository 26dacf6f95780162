// `millviz check` and `millviz list` (runs/check.h).
#include "check.h"

#include <cmath>
#include <cstdio>

#include "constants.h"
#include "kinematics.h"
#include "run.h"
#include "scene.h"
#include "simulation.h"

namespace millviz {

int check_command(const std::string& scene_arg, double dt_override) {
  Scene s = load_scene(scene_arg);
  if (dt_override > 0) s.dt_s = dt_override;
  std::printf("scene %s (%s)\n  dt = %g s, wall scheme = %s, contact end = %s, reading = %s\n", s.name.c_str(),
              s.source.c_str(), s.dt_s, wall_scheme_name(s.wall_scheme),
              s.contact_end == ContactEnd::ZeroOverlap ? "zero overlap" : "no attraction", s.reading.c_str());
  std::printf("\n%-18s %10s %10s %10s %10s %8s %7s %9s %8s %9s %9s %-8s %6s %12s %8s %9s\n", "class", "kappa",
              "gamma", "m_eff", "omega0", "zeta", "e", "t_c", "w0*dt", "g*dt/m", "set", "scheme", "stable",
              "dt_max_expl", "e(dt)", "t_c(dt)");
  std::printf("%-18s %10s %10s %10s %10s %8s %7s %9s %8s %9s %9s %-8s %6s %12s %8s %9s\n", "", "[kg/s^2]", "[kg/s]",
              "[kg]", "[rad/s]", "[-]", "[-]", "[s]", "[-]", "[-]", "", "", "", "[s]", "[-]", "[s]");
  bool all_stable = true;
  for (const auto& r : stability_report(s)) {
    const auto& a = r.analysis;
    all_stable &= !r.refuses();
    std::printf("%-18s %10.4g %10.4g %10.4g %10.4g %8.4g %7.4f %9.3g %8.3g %9.3g %9s %-8s %6s %12.3g ",
                pair_class_name(r.cls), a.kappa, a.gamma, a.m_eff, a.omega0, a.zeta, a.restitution, a.contact_time,
                a.omega0_dt, a.gamma_dt_m, s.pair_set_name[int(r.cls)].c_str(), r.scheme.c_str(),
                r.stable ? "yes" : (r.occurs ? "NO" : "n/a"), a.explicit_dt_max);  // n/a: cannot occur (no particles)
    if (r.stable) std::printf("%8.4f %9.3g\n", r.at_dt.restitution, r.at_dt.contact_time);
    else std::printf("%8s %9s\n", "-", "-");
  }
  const double vp = kPi / 6 * std::pow(s.particle_diameter_m, 3), vb = kPi / 6 * std::pow(s.ball_diameter_m, 3);
  std::printf("\nimplied densities: powder %.4g kg/m^3, ball %.4g kg/m^3 (mass and diameter are independent inputs)\n",
              s.particle_mass_kg / vp, s.ball_mass_kg / vb);
  const auto mp = vial_motion_params(s);
  const double w = 2 * kPi * s.frequency_hz;
  std::printf("vial: peak centre acceleration %.4g m/s^2 = %.3g g (sampled; L theta0 w^2 = %.4g m/s^2), "
              "stroke 2 L sin(theta0) = %.4g m, peak speed L theta0 w = %.4g m/s\n",
              peak_centre_acceleration(mp), peak_centre_acceleration(mp) / kStandardGravity_m_s2,
              s.arm_length_m * s.theta0_rad * w * w, 2 * s.arm_length_m * std::sin(s.theta0_rad),
              s.arm_length_m * s.theta0_rad * w);
  std::printf("e(dt), t_c(dt): restitution and contact time of one isolated collision with the scheme in use at this dt\n");
  if (!all_stable) {
    try {
      require_stable(s);
    } catch (const UnstableSchemeError& e) {
      std::fprintf(stderr, "millviz: %s\n", e.what());
    }
    return kRefused;
  }
  std::printf("stable: yes\n");
  return kOk;
}

int list_command() {
  std::printf("%-8s %8s %12s %10s %9s  %s\n", "scene", "nu[Hz]", "k[1/s]", "d_ig[m]", "alpha_min", "description");
  for (const auto& n : embedded_scene_names()) {
    Scene s = load_scene(n);
    std::printf("%-8s %8.3g %12.4g %10.3g %9.3g  %s\n", n.c_str(), s.frequency_hz, s.rate_constant_per_s,
                s.ignition_gap_m, s.alpha_min, s.description.c_str());
  }
  return kOk;
}

int list_keys_command(bool markdown) {
  if (markdown) {
    std::fputs(scene_schema_markdown().c_str(), stdout);
    return kOk;
  }
  std::printf("%-34s %-15s %-14s %-12s %s\n", "key", "type", "unit", "effect", "default (scenes/base.toml)");
  for (const auto& k : scene_schema()) {
    const std::string key = k.section.empty() ? k.name : "[" + k.section + "] " + k.name;
    std::printf("%-34s %-15s %-14s %-12s %s\n", key.c_str(), k.type.c_str(), k.unit.c_str(), k.effect.c_str(), k.default_text.c_str());
  }
  return kOk;
}

}  // namespace millviz
