// The run folder (docs/outputs.md): every file name a run writes, the folder being written, and
// the readers that figures/ and the tests use to read a run back (the writers are in run_writers.h).
// Nothing else in millviz spells a run file's name or layout. Include-light: scenes/ and util/ only.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "scene.h"

namespace millviz {

// File names inside a run folder.
namespace run_files {
inline constexpr const char* kManifest = "manifest.json";
inline constexpr const char* kImpacts = "impacts.csv";
inline constexpr const char* kEnergy = "energy.csv";
inline constexpr const char* kHistograms = "x_histograms.csv";
inline constexpr const char* kCompactness = "compactness.csv";
inline constexpr const char* kAlphaCum = "alpha_cum.csv";
inline constexpr const char* kIgnition = "ignition.csv";
inline constexpr const char* kSnapshotDir = "snapshots";
inline constexpr const char* kCheckpoint = "checkpoint.traj";           // --no-cache: the resumable state
inline constexpr const char* kNonFiniteCheckpoint = "nonfinite-checkpoint.traj";  // state at a non-finite step
std::string snapshot(long step);          // "snapshots/snap_<step, 9 digits>.vtk" (legacy VTK)
std::string snapshot_xml(long step);      // "snapshots/snap_<step, 9 digits>.vtp" (VTK XML, listed in the .pvd)
inline constexpr const char* kSnapshotSeries = "snapshots/snapshots.pvd";  // ParaView time series of the .vtp files
std::string still(double t_s);            // "still_t<t, 9 significant digits, trailing zeros dropped>.png", e.g. still_t0.1.png
std::string video(const std::string& scene_name);  // "<scene>.mp4"
}  // namespace run_files

// A run folder being written: every file goes in atomically and is listed, in writing order, for the
// manifest's "outputs".
class RunFolder {
 public:
  explicit RunFolder(std::filesystem::path dir) : dir_(std::move(dir)) {}
  const std::filesystem::path& dir() const { return dir_; }
  std::filesystem::path path(const std::string& name) const { return dir_ / name; }
  void write(const std::string& name, std::string_view content);  // atomic; records `name`
  void record(const std::string& name) { written_.push_back(name); }  // a file written by its own writer
  const std::vector<std::string>& written() const { return written_; }

 private:
  std::filesystem::path dir_;
  std::vector<std::string> written_;
};

// Reader of a snapshot written by vtk_snapshot (run_writers.h): particle positions by id, alpha (0 when absent), ball.
struct SnapshotFile {
  double t_s = 0;
  std::vector<float> xyz, alpha;  // 3 per particle [m]; 1 per particle [-]
  std::array<float, 3> ball{};    // [m]
  std::vector<double> positions_m, velocities_m_s;  // 3 per particle, as written (9 significant digits) [m], [m/s]
  std::array<double, 3> ball_position_m{};         // [m]
};
SnapshotFile read_vtk_snapshot(const std::filesystem::path& p);

// What figures/ reads of a finished run folder.
struct RunData {
  std::string name;
  Scene scene;
  std::filesystem::path dir;
  std::vector<double> t_ig;                 // [s] per particle id, +inf: never (ignition.csv)
  std::vector<double> ac_t, ac;             // alpha_cum.csv
  struct Hist {
    double t_s = 0;
    std::vector<double> x_m, f_per_m;
  };
  std::vector<Hist> hists;                  // x_histograms.csv
  struct Imp {
    double t_s, speed_m_s, ke_before_j, ke_after_j;
    int wall;
  };
  std::vector<Imp> impacts;                 // impacts.csv
  double t05_s = -1;                        // manifest: t at alpha_cum = 0.5
  bool grows_past_end = false;              // manifest: the run stopped at its horizon while still spreading
  int ignited = 0;                          // particles ignited (ignition.csv)
  std::string seed_note;                    // set by `figures` when a dying default seed was replaced, e.g. "seed 3; dies out in 2 of the 3 seeds tried"
  SnapshotFile snapshot(long step) const;   // snapshots/<run_files::snapshot(step)>
  bool has_snapshot(long step) const;
};
RunData load_run(const std::string& name, const std::filesystem::path& dir);
// One line of a millviz CSV file split at its commas; a field in double quotes may hold commas ("" is a
// quote), as table1.csv's trajectory and end_reason do.
std::vector<std::string> split_csv_line(const std::string& line);
// A field as split_csv_line reads it back: as it is, or in double quotes (quotes doubled) when it holds a
// comma, a quote or a line break.
std::string csv_field(const std::string& v);
// The rows of a run folder's CSV file after its header, split by split_csv_line; throws naming a missing file.
std::vector<std::vector<std::string>> read_csv_rows(const std::filesystem::path& p);

// A CSV file of a run folder read by its header's column names (a missing column or a value that is not
// a number throws, naming the file, the column and the line).
class CsvTable {
 public:
  CsvTable(std::filesystem::path path, std::vector<std::string> header, std::vector<std::vector<std::string>> rows);
  bool has(const std::string& column) const;
  const std::vector<std::string>& header() const { return header_; }
  std::vector<double> column(const std::string& name) const;            // [the column's unit]
  std::vector<std::string> text_column(const std::string& name) const;
  std::size_t rows() const { return rows_.size(); }

 private:
  std::size_t index(const std::string& name) const;
  std::filesystem::path path_;
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};
CsvTable read_csv_table(const std::filesystem::path& p);

}  // namespace millviz
