// Scene parsing: the embedded scenes carry Table 1, and each broken file in tests/scenes/broken
// gives its expected message (file:line, key, value, accepted range).
#include <gtest/gtest.h>

#include <string>

#include "contact.h"
#include "scene.h"

using namespace millviz;

namespace {
std::string message_for(const std::string& file) {
  try {
    load_scene(std::string(MILLVIZ_TEST_SCENES) + "/broken/" + file);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "(no error)";
}
}  // namespace

TEST(Scenes, EmbeddedScenesCarryTable1) {
  struct Row {
    int run;
    double nu, k, dig, amin;
  };
  const Row table1[] = {{1, 14.6, 684.5, 7e-4, 0.3},   {2, 21.6, 684.5, 7e-4, 0.3},   {3, 21.6, 684.5, 7e-5, 0.3},
                        {4, 14.6, 684.5, 7e-5, 0.3},   {5, 14.6, 68.45, 7e-4, 0.3},   {6, 14.6, 68.45, 7e-5, 0.3},
                        {7, 21.6, 68.45, 7e-4, 0.3},   {8, 21.6, 68.45, 7e-5, 0.3},   {9, 14.6, 6.845, 7e-4, 0.3},
                        {10, 14.6, 6.845, 7e-5, 0.3},  {11, 21.6, 6.845, 7e-4, 0.3},  {12, 21.6, 6.845, 7e-5, 0.3},
                        {13, 14.6, 0.6845, 7e-5, 0.3}, {14, 14.6, 0.06845, 7e-5, 0.3}, {15, 14.6, 0.06845, 7e-5, 0.05},
                        {16, 11.6, 684.5, 7e-4, 0.3}};
  for (const auto& r : table1) {
    char name[8];
    std::snprintf(name, sizeof name, "run%02d", r.run);
    const Scene s = load_scene(name);
    EXPECT_DOUBLE_EQ(s.frequency_hz, r.nu) << name;
    EXPECT_DOUBLE_EQ(s.rate_constant_per_s, r.k) << name;
    EXPECT_DOUBLE_EQ(s.ignition_gap_m, r.dig) << name;
    EXPECT_DOUBLE_EQ(s.alpha_min, r.amin) << name;
    EXPECT_EQ(s.particle_count, 5000);
    EXPECT_DOUBLE_EQ(s.dt_s, 5e-6);
  }
}

// The default scenes use the design reading (docs/model.md: the one the paper's Verlet at 5 us can run):
// the wall set for the ball's walls, the particle set for every powder contact. The literal reading gives
// the powder's walls the wall set too.
TEST(Scenes, ReadingsAssignTheContactSets) {
  EXPECT_EQ(load_scene("run01").reading, "design");
  const Scene l = parse_scene({"literal.toml", "base = \"run01\"\n[contacts]\nreading = \"literal\"\n"});
  EXPECT_EQ(l.reading, "literal");
  EXPECT_DOUBLE_EQ(l.pair[int(PairClass::BallWall)].kappa_kg_s2, 4.14e6);
  EXPECT_DOUBLE_EQ(l.pair[int(PairClass::ParticleWall)].kappa_kg_s2, 4.14e6);
  EXPECT_DOUBLE_EQ(l.pair[int(PairClass::ParticleWall)].gamma_kg_s, 55.452);
  EXPECT_DOUBLE_EQ(l.pair[int(PairClass::ParticleParticle)].kappa_kg_s2, 362.2);
  const Scene d = load_scene("run01");
  EXPECT_DOUBLE_EQ(d.pair[int(PairClass::BallWall)].kappa_kg_s2, 4.14e6);
  EXPECT_DOUBLE_EQ(d.pair[int(PairClass::ParticleWall)].kappa_kg_s2, 362.2);
  EXPECT_DOUBLE_EQ(d.pair[int(PairClass::ParticleWall)].gamma_kg_s, 4.85e-3);
}

TEST(Scenes, MechanicalHashIgnoresReactionKeys) {
  EXPECT_EQ(mechanical_input_hash(load_scene("run01")), mechanical_input_hash(load_scene("run04")));
  EXPECT_EQ(mechanical_input_hash(load_scene("run01")), mechanical_input_hash(load_scene("run15")));
  EXPECT_NE(mechanical_input_hash(load_scene("run01")), mechanical_input_hash(load_scene("run02")));
  EXPECT_NE(full_input_hash(load_scene("run01")), full_input_hash(load_scene("run04")));
}

TEST(Scenes, BrokenFilesGiveTheirMessages) {
  struct Case {
    const char* file;
    std::vector<std::string> expect;
  };
  const Case cases[] = {
      {"unknown_key.toml", {"unknown_key.toml:4", "unknown key [vial] radius_mm", "known keys here: length_m, radius_m"}},
      {"unknown_table.toml", {"unknown_table.toml:3", "unknown table [vail]"}},
      {"wrong_type.toml", {"wrong_type.toml:3", "[kinematics] frequency_hz = \"fast\" must be a number [Hz]"}},
      {"out_of_range.toml",
       {"out_of_range.toml:3", "[kinematics] frequency_hz = 500 is out of range", "accepted range: 0 < value <= 100 [Hz]"}},
      {"non_finite.toml", {"non_finite.toml:3", "[integration] dt_s = nan is not finite", "[s]"}},
      {"missing_key.toml", {"missing_key.toml", "missing key [vial] length_m"}},
      {"alpha_min_half.toml", {"alpha_min_half.toml:3", "alpha_min = 0.5", "empty ignition window", "0 <= value < 0.5"}},
      {"syntax.toml", {"syntax.toml:2", "TOML syntax error"}},
      {"bad_base.toml", {"bad_base.toml:1", "base = \"nonexistent\" names no embedded scene"}},
      {"bad_enum.toml", {"bad_enum.toml:3", "reading = \"loose\" is not accepted", "accepted: \"design\", \"literal\""}},
      {"negative_count.toml", {"negative_count.toml:3", "particle_count = -5 is out of range", "0 <= value <= 200000"}},
      {"array_length.toml", {"array_length.toml:3", "gravity_m_s2 has 2 elements", "accepted: 3 to 3"}},
      {"integer_type.toml", {"integer_type.toml:3", "particle_count = 5000.5", "must be an integer"}},
      {"bad_preset.toml", {"bad_preset.toml:3", "preset = \"fastest\" is not accepted", "\"veryfast\"", "\"veryslow\""}},
  };
  for (const auto& c : cases) {
    const std::string m = message_for(c.file);
    for (const auto& e : c.expect) EXPECT_NE(m.find(e), std::string::npos) << c.file << ": expected \"" << e << "\" in\n" << m;
  }
}

TEST(Scenes, UnknownSceneNameListsTheEmbeddedOnes) {
  try {
    load_scene("run99");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("run01"), std::string::npos) << e.what();
  }
}

// The schema (scenes/scene.h scene_schema): every key has its default in scenes/base.toml (which every
// embedded scene inherits, so every key is given), and the keys of effect "mechanics" are those the
// mechanical input hash covers: a change to one of them gives another trajectory, a change elsewhere not.
TEST(SceneSchema, EveryKeyHasItsDefaultAndTheHashFollowsTheEffect) {
  int keys = 0;
  for (const auto& k : scene_schema()) {
    if (k.section.empty() || k.type == "(derived)") continue;
    ++keys;
    EXPECT_FALSE(k.default_text.empty()) << "[" << k.section << "] " << k.name << " has no value in scenes/base.toml";
  }
  EXPECT_GE(keys, 60);
  const Scene base = load_scene("run01");
  auto over = [](const std::string& keys) { return parse_scene({"t/over.toml", "base = \"run01\"\n" + keys}); };
  EXPECT_NE(mechanical_input_hash(over("[vial]\nradius_m = 0.02\n")), mechanical_input_hash(base));
  EXPECT_NE(mechanical_input_hash(over("[contacts.literal]\nball_wall = \"particle\"\n[contacts]\nreading = \"literal\"\n")),
            mechanical_input_hash(over("[contacts]\nreading = \"literal\"\n")));
  EXPECT_NE(mechanical_input_hash(over("[integration]\nseed = 3\n")), mechanical_input_hash(base));
  EXPECT_EQ(mechanical_input_hash(over("[reaction]\nalpha_min = 0.2\n")), mechanical_input_hash(base));
  EXPECT_EQ(mechanical_input_hash(over("[render]\ncamera = \"axial\"\n[video]\ncrf = 20\n")), mechanical_input_hash(base));
  EXPECT_NE(full_input_hash(over("[render]\ncamera = \"axial\"\n")), full_input_hash(base));
}

// [contacts.target.<class>]: a class's set from a target (e, t_c) or (e, kappa) for an effective mass; the
// analytic restitution and contact time of the set it gives (sim/contact.h analyse_contact) are the target,
// the other classes keep the reading's sets, the hash follows, and an incomplete or contradictory table is
// refused naming file:line and what it needs.
TEST(Scenes, ContactTargetsGiveTheirRestitutionAndContactTime) {
  auto over = [](const std::string& keys) { return parse_scene({"t/target.toml", "base = \"run01\"\n" + keys}); };
  const Scene base = load_scene("run01");
  const Scene bw = over("[contacts.target.ball_wall]\nrestitution = 0.4\ncontact_time_s = 1.2e-4\n");
  const int c = int(PairClass::BallWall);
  const auto a = analyse_contact(bw.pair[c].kappa_kg_s2, bw.pair[c].gamma_kg_s, bw.effective_mass_kg(PairClass::BallWall), bw.dt_s);
  EXPECT_NEAR(a.restitution, 0.4, 1e-12);
  EXPECT_NEAR(a.contact_time, 1.2e-4, 1e-16);
  EXPECT_EQ(bw.pair_set_name[c], "target");
  for (int k = 1; k < kPairClassCount; ++k) EXPECT_EQ(bw.pair[k].kappa_kg_s2, base.pair[k].kappa_kg_s2);
  EXPECT_NE(mechanical_input_hash(bw), mechanical_input_hash(base));
  // at the particle stiffness, for a stated mass
  const Scene pw = over("[contacts.target.particle_wall]\nrestitution = 0.2\nkappa_kg_s2 = 362.2\nmass_kg = 1e-6\n");
  const int p = int(PairClass::ParticleWall);
  EXPECT_EQ(pw.pair[p].kappa_kg_s2, 362.2);
  EXPECT_NEAR(analyse_contact(pw.pair[p].kappa_kg_s2, pw.pair[p].gamma_kg_s, 1e-6, pw.dt_s).restitution, 0.2, 1e-12);
  const std::pair<const char*, const char*> bad[] = {
      {"[contacts.target.ball_wall]\nrestitution = 0.5\n", "t/target.toml:3: table [contacts.target.ball_wall] needs restitution"},
      {"[contacts.target.ball_wall]\nrestitution = 0.5\ncontact_time_s = 1e-4\nkappa_kg_s2 = 1e6\n", "one of contact_time_s"},
      {"[contacts.target.ball_wall]\nrestitution = 1.0\ncontact_time_s = 1e-4\n", "restitution = 1 is an elastic contact"},
      {"[contacts.target.ball_wall]\nrestitution = 0.5\ncontact_time_s = -1e-4\n", "t/target.toml:4: key [contacts.target.ball_wall] contact_time_s = -1e-04 is out of range"},
  };
  for (const auto& [keys, want] : bad) {
    std::string m;
    try {
      over(keys);
    } catch (const SceneError& e) {
      m = e.what();
    }
    EXPECT_NE(m.find(want), std::string::npos) << keys << "\nmessage: " << m;
  }
}
