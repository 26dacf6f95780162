// `millviz study FILE.toml` (docs/studies.md): which unstated assumption explains a difference from the
// paper. A study file names the runs, seeds and readings, the scene keys to vary (values per key, one key at
// a time or as a grid), the keys every point shares, and the claims to evaluate, each with the outcome that
// would count as "explains the difference", written before the study runs. Every point is an ensemble
// (runs/ensemble.h) of its own under DIR/points/, planned, run (local workers or a Slurm array), resumed and
// collected by the ensemble machinery; the study then reads each point's claims.json into study.csv,
// study.md and one plot per key and claim.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "ensemble.h"

namespace millviz {

// One varied key: [section] key takes each of `values` (TOML value texts, e.g. "0.5" or "\"literal\"").
struct StudyKey {
  std::string section, key;
  std::vector<std::string> values;
  std::vector<double> numbers;  // the values as numbers when every one is a number (plots), else empty
  int line = 0;                 // its line in the study file
  std::string name() const { return section + "." + key; }
};

// A claim the study evaluates and its prior: "agrees" (explained when the primary definition's verdict
// is agrees at a point) or "value_in" (explained when its median lies in [lo, hi] at a point).
struct StudyClaim {
  std::string id, explains, why;
  double lo = 0, hi = 0;  // value_in's range
  int line = 0;
};

struct Study {
  std::filesystem::path file;  // the study file as given
  std::string text;            // its contents (copied into the study folder)
  std::string description;
  std::vector<std::string> runs;      // scene names or paths, or table1
  int seeds = 8;
  std::vector<std::string> readings = {"design"};
  bool grid = false;                  // every combination of the varied keys, else one key at a time
  std::vector<StudyKey> vary;
  std::vector<KeyValue> fixed;        // keys every point gets
  std::vector<StudyClaim> claims;
};

// One point: the value index of each varied key set there (-1: the key is not set; the scene's value).
struct StudyPoint {
  std::string name;             // "p01", ...: its folder DIR/points/<name>
  std::vector<int> choice;      // per Study::vary
  std::string label;            // "contacts.target.ball_wall.restitution = 0.5"
  std::string keys_text;        // the TOML laid over every member's scene
};

// Reads and checks a study file; every message names file:line, the key and what is accepted. Each
// point's keys are loaded over each run before anything is written, so a bad value is refused up front.
Study read_study(const std::filesystem::path& file);
std::vector<StudyPoint> study_points(const Study& s);

struct StudyRequest {
  std::filesystem::path file;
  std::filesystem::path out;          // default out/study/<file stem>
  int jobs = 1, threads = 1;
  bool progress = true;
  std::filesystem::path cache;        // trajectory cache (default: the user's)
  std::optional<SlurmOptions> slurm;  // --slurm: write each point's plan and sbatch file, run nothing
  bool submit = false;
};
int study_command(const StudyRequest& req);

}  // namespace millviz
