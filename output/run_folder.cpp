#include "run_folder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "io.h"
#include "run_writers.h"

namespace millviz {

namespace fs = std::filesystem;

namespace run_files {
std::string snapshot(long step) {
  char name[64];
  std::snprintf(name, sizeof name, "snap_%09ld.vtk", step);
  return std::string(kSnapshotDir) + "/" + name;
}
std::string snapshot_xml(long step) {
  std::string s = snapshot(step);
  return s.replace(s.size() - 4, 4, ".vtp");
}
std::string still(double t_s) {
  char name[64];
  std::snprintf(name, sizeof name, "still_t%s.png", fmt_sig(t_s, 9).c_str());  // 9 digits: the step's time without float noise
  return name;
}
std::string video(const std::string& scene_name) { return scene_name + ".mp4"; }
}  // namespace run_files

void RunFolder::write(const std::string& name, std::string_view content) {
  write_file_atomic(dir_ / name, content);
  written_.push_back(name);
}

std::string impacts_csv(const std::vector<Impact>& impacts, double t_last_s) {
  std::ostringstream o;
  o << "t_start_s,t_end_s,wall,normal_speed_m_s,ke_before_J,ke_after_J,min_gap_m,n_compressed,compressed_ids,"
       "normal_speed_after_m_s\n";
  for (const auto& im : impacts) {
    if (im.t_end_s > t_last_s) break;
    o << fmt(im.t_start_s) << ',' << fmt(im.t_end_s) << ',' << wall_name(im.wall) << ',' << fmt(im.normal_speed_m_s)
      << ',' << fmt(im.ke_before_j) << ',' << fmt(im.ke_after_j) << ',' << fmt(im.min_gap_m) << ','
      << im.compressed.size() << ',';
    for (std::size_t k = 0; k < im.compressed.size(); ++k) o << (k ? " " : "") << im.compressed[k];
    o << ',' << fmt(im.normal_speed_after_m_s) << '\n';
  }
  return o.str();
}

std::string energy_csv(const std::vector<IndicatorRow>& rows, long last_step, double dt_s) {
  std::ostringstream e;
  e << "t_s,kinetic_J,spring_J,work_fictitious_J,dissipated_J,residual_J\n";
  for (const auto& r : rows) {
    if (r.step > last_step) break;
    e << fmt(static_cast<double>(r.step) * dt_s) << ',' << fmt(r.kinetic_j) << ',' << fmt(r.spring_j) << ','
      << fmt(r.work_fictitious_j) << ',' << fmt(r.dissipated_j) << ',' << fmt(r.residual_j) << '\n';
  }
  return e.str();
}

std::string compactness_csv(const std::vector<IndicatorRow>& rows, long last_step, double dt_s) {
  std::ostringstream e;
  e << "t_s,near_wall_fraction,x_extent90_m,near_wall2_fraction,wall_contact_fraction\n";
  for (const auto& r : rows) {
    if (r.step > last_step) break;
    if (r.near_wall_fraction < 0) continue;  // not recorded
    e << fmt(static_cast<double>(r.step) * dt_s) << ',' << fmt(r.near_wall_fraction) << ',' << fmt(r.x_extent90_m) << ','
      << fmt(r.near_wall2_fraction) << ',' << fmt(r.wall_contact_fraction) << '\n';
  }
  return e.str();
}

std::string histograms_csv(const std::vector<Histogram>& hs, int n) {
  std::ostringstream o;
  o << "t_s,x_lo_m,x_hi_m,x_center_m,count,fraction,f_per_m\n";
  for (const auto& h : hs)
    for (std::size_t b = 0; b < h.counts.size(); ++b) {
      const double lo = h.x_lo_m + b * h.bin_m;
      const double frac = n > 0 ? static_cast<double>(h.counts[b]) / n : 0.0;
      o << fmt(h.t_s) << ',' << fmt(lo) << ',' << fmt(lo + h.bin_m) << ',' << fmt(lo + 0.5 * h.bin_m) << ','
        << h.counts[b] << ',' << fmt(frac) << ',' << fmt(frac / h.bin_m) << '\n';
    }
  return o.str();
}

std::string alpha_cum_csv(const AlphaCumCurve& c) {
  std::ostringstream a;
  a << "t_s,alpha_cum,n_ignited\n";
  for (std::size_t k = 0; k < c.t_s.size(); ++k) a << fmt(c.t_s[k]) << ',' << fmt(c.alpha_cum[k]) << ',' << c.n_ignited[k] << '\n';
  return a.str();
}

std::string ignition_csv(const ReactionResult& r) {
  std::ostringstream o;
  o << "particle_id,t_ig_s,igniter_id,gap_at_ignition_m\n";
  for (int id : r.order) {
    o << id << ',' << fmt(r.t_ig[id]) << ',' << r.igniter[id] << ',';
    if (!r.gap_m.empty()) o << fmt(r.gap_m[id]);
    o << '\n';
  }
  return o.str();
}

std::string vtk_snapshot(const Scene& scene, const SnapshotRecord& r, const std::vector<double>* alpha) {
  const int n = static_cast<int>(r.x.size());
  std::ostringstream o;
  o.precision(9);
  o << "# vtk DataFile Version 3.0\n"
    << "millviz snapshot scene=" << scene.name << " t_s=" << fmt(r.t_s) << " step=" << r.step
    << " (vial frame, SI units)\nASCII\nDATASET POLYDATA\n";
  o << "POINTS " << n + 1 << " double\n";
  for (int i = 0; i < n; ++i) o << r.x[i] << ' ' << r.y[i] << ' ' << r.z[i] << '\n';
  const Vec3 b = r.ball_x, bv = r.ball_v;
  o << b.x << ' ' << b.y << ' ' << b.z << '\n';
  o << "VERTICES " << n + 1 << ' ' << 2 * (n + 1) << '\n';
  for (int i = 0; i <= n; ++i) o << "1 " << i << '\n';
  // alpha first: the scalar a reader (ParaView, VisIt) shows by default; then id, kind, radius
  o << "POINT_DATA " << n + 1 << "\n";
  if (alpha) {
    o << "SCALARS alpha double 1\nLOOKUP_TABLE default\n";
    for (int i = 0; i < n; ++i) o << (*alpha)[i] << '\n';
    o << 0 << '\n';
  }
  o << "SCALARS id int 1\nLOOKUP_TABLE default\n";
  for (int i = 0; i <= n; ++i) o << i << '\n';
  o << "SCALARS kind int 1\nLOOKUP_TABLE default\n";
  for (int i = 0; i <= n; ++i) o << (i == n ? 1 : 0) << '\n';
  o << "SCALARS radius double 1\nLOOKUP_TABLE default\n";
  for (int i = 0; i < n; ++i) o << scene.particle_radius_m() << '\n';
  o << scene.ball_radius_m() << '\n';
  o << "VECTORS velocity double\n";
  for (int i = 0; i < n; ++i) o << r.vx[i] << ' ' << r.vy[i] << ' ' << r.vz[i] << '\n';
  o << bv.x << ' ' << bv.y << ' ' << bv.z << '\n';
  return o.str();
}

std::string vtp_snapshot(const Scene& scene, const SnapshotRecord& r, const std::vector<double>* alpha) {
  const int n = static_cast<int>(r.x.size());
  std::ostringstream o;
  o.precision(9);  // as the legacy file: positions to 1e-9 relative, well below a particle's 1.5e-4 m radius
  o << "<?xml version=\"1.0\"?>\n"
    << "<!-- millviz snapshot scene=" << scene.name << " t_s=" << fmt(r.t_s) << " step=" << r.step
    << " (vial frame, SI units) -->\n"
    << "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n"
    << "<FieldData>\n<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">"
    << fmt(r.t_s) << "</DataArray>\n</FieldData>\n"
    << "<Piece NumberOfPoints=\"" << n + 1 << "\" NumberOfVerts=\"" << n + 1
    << "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
  o << "<PointData Scalars=\"" << (alpha ? "alpha" : "kind") << "\" Vectors=\"velocity\">\n";
  o << "<DataArray type=\"Int32\" Name=\"id\" format=\"ascii\">\n";
  for (int i = 0; i <= n; ++i) o << i << '\n';
  o << "</DataArray>\n<DataArray type=\"Int32\" Name=\"kind\" format=\"ascii\">\n";
  for (int i = 0; i <= n; ++i) o << (i == n ? 1 : 0) << '\n';
  o << "</DataArray>\n<DataArray type=\"Float64\" Name=\"radius\" format=\"ascii\">\n";  // [m]
  for (int i = 0; i < n; ++i) o << scene.particle_radius_m() << '\n';
  o << scene.ball_radius_m() << "\n</DataArray>\n";
  if (alpha) {
    o << "<DataArray type=\"Float64\" Name=\"alpha\" format=\"ascii\">\n";
    for (int i = 0; i < n; ++i) o << (*alpha)[i] << '\n';
    o << "0\n</DataArray>\n";
  }
  o << "<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n";  // [m/s]
  for (int i = 0; i < n; ++i) o << r.vx[i] << ' ' << r.vy[i] << ' ' << r.vz[i] << '\n';
  o << r.ball_v.x << ' ' << r.ball_v.y << ' ' << r.ball_v.z << "\n</DataArray>\n</PointData>\n";
  o << "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";  // [m]
  for (int i = 0; i < n; ++i) o << r.x[i] << ' ' << r.y[i] << ' ' << r.z[i] << '\n';
  o << r.ball_x.x << ' ' << r.ball_x.y << ' ' << r.ball_x.z << "\n</DataArray>\n</Points>\n";
  // one vertex cell per point
  o << "<Verts>\n<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n";
  for (int i = 0; i <= n; ++i) o << i << '\n';
  o << "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n";
  for (int i = 0; i <= n; ++i) o << i + 1 << '\n';
  o << "</DataArray>\n</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  return o.str();
}

std::string pvd_collection(const std::vector<std::pair<double, std::string>>& time_file) {
  std::ostringstream o;
  o << "<?xml version=\"1.0\"?>\n<!-- millviz snapshots: timestep = simulated time [s] -->\n"
       "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n";
  for (const auto& [t, f] : time_file)
    o << "<DataSet timestep=\"" << fmt_sig(t, 12) << "\" group=\"\" part=\"0\" file=\"" << f << "\"/>\n";
  o << "</Collection>\n</VTKFile>\n";
  return o.str();
}

SnapshotFile read_vtk_snapshot(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error(p.string() + ": missing snapshot");
  SnapshotFile s;
  std::string line;
  std::getline(in, line);
  std::getline(in, line);
  if (auto k = line.find("t_s="); k != std::string::npos) s.t_s = std::stod(line.substr(k + 4));
  std::string w;
  long n = 0;
  while (in >> w)
    if (w == "POINTS") break;
  in >> n >> w;
  if (!in || n < 1) throw std::runtime_error(p.string() + ": no POINTS section");
  std::vector<double> pts(3 * n);
  for (auto& v : pts) in >> v;
  for (long i = 0; i + 1 < n; ++i)
    for (int c = 0; c < 3; ++c) s.xyz.push_back(static_cast<float>(pts[3 * i + c]));
  for (int c = 0; c < 3; ++c) s.ball[c] = static_cast<float>(pts[3 * (n - 1) + c]);  // the ball is the last point
  for (int c = 0; c < 3; ++c) s.ball_position_m[c] = pts[3 * (n - 1) + c];
  pts.resize(3 * (n - 1));
  s.positions_m = std::move(pts);
  bool has_alpha = false;
  while (in >> w) {  // the alpha scalars (when the run had the reaction), then the velocity vectors
    if (w == "alpha") {
      in >> w >> w >> w >> w;  // double 1 LOOKUP_TABLE default
      for (long i = 0; i + 1 < n; ++i) {
        double a;
        in >> a;
        s.alpha.push_back(static_cast<float>(a));
      }
      has_alpha = true;
    } else if (w == "velocity") {
      in >> w;  // double
      s.velocities_m_s.resize(3 * (n - 1));
      for (auto& v : s.velocities_m_s) in >> v;
      break;
    }
  }
  if (!has_alpha) s.alpha.clear();
  s.alpha.resize(n - 1, 0.0f);
  if (s.velocities_m_s.size() != static_cast<std::size_t>(3 * (n - 1)) || in.fail())
    throw std::runtime_error(p.string() + ": no complete velocity section");
  return s;
}

std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\"\n") == std::string::npos) return v;
  std::string q = "\"";
  for (char ch : v) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> r(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') r.back() += '"', ++i;
    else if (c == '"') quoted = !quoted;
    else if (c == ',' && !quoted) r.emplace_back();
    else r.back() += c;
  }
  return r;
}

std::vector<std::vector<std::string>> read_csv_rows(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error(p.string() + ": missing (the run did not write it)");
  std::vector<std::vector<std::string>> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) rows.push_back(split_csv_line(line));
  return rows;
}


CsvTable::CsvTable(fs::path path, std::vector<std::string> header, std::vector<std::vector<std::string>> rows)
    : path_(std::move(path)), header_(std::move(header)), rows_(std::move(rows)) {}

bool CsvTable::has(const std::string& column) const {
  return std::find(header_.begin(), header_.end(), column) != header_.end();
}

std::size_t CsvTable::index(const std::string& name) const {
  const auto it = std::find(header_.begin(), header_.end(), name);
  if (it == header_.end()) throw std::runtime_error(path_.string() + ": no column \"" + name + "\" in its header");
  return static_cast<std::size_t>(it - header_.begin());
}

std::vector<std::string> CsvTable::text_column(const std::string& name) const {
  const std::size_t k = index(name);
  std::vector<std::string> v;
  v.reserve(rows_.size());
  for (const auto& r : rows_) v.push_back(k < r.size() ? r[k] : std::string());  // a trailing empty cell is not split off
  return v;
}

std::vector<double> CsvTable::column(const std::string& name) const {
  const auto text = text_column(name);
  std::vector<double> v;
  v.reserve(text.size());
  for (std::size_t q = 0; q < text.size(); ++q) {
    try {
      std::size_t used = 0;
      v.push_back(text[q].empty() ? std::numeric_limits<double>::quiet_NaN() : std::stod(text[q], &used));
      if (!text[q].empty() && used != text[q].size()) throw std::invalid_argument("trailing characters");
    } catch (const std::exception&) {
      throw std::runtime_error(path_.string() + ":" + std::to_string(q + 2) + ": column \"" + name + "\": \"" + text[q] + "\" is not a number");
    }
  }
  return v;
}

CsvTable read_csv_table(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error(p.string() + ": missing (the run did not write it)");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::string cell;
  std::istringstream hs(line);
  while (std::getline(hs, cell, ',')) header.push_back(cell);
  in.close();
  return CsvTable(p, std::move(header), read_csv_rows(p));
}

SnapshotFile RunData::snapshot(long step) const { return read_vtk_snapshot(dir / run_files::snapshot(step)); }
bool RunData::has_snapshot(long step) const { return fs::exists(dir / run_files::snapshot(step)); }

RunData load_run(const std::string& name, const fs::path& dir) {
  RunData r;
  r.name = name;
  r.dir = dir;
  r.scene = load_scene(name);
  r.t_ig.assign(r.scene.particle_count, std::numeric_limits<double>::infinity());
  {  // every file read by its header's column names (CsvTable)
    const CsvTable ig = read_csv_table(dir / run_files::kIgnition);
    const auto id = ig.column("particle_id"), t = ig.column("t_ig_s");
    for (std::size_t k = 0; k < id.size(); ++k) r.t_ig.at(static_cast<std::size_t>(id[k])) = t[k];
    const CsvTable ac = read_csv_table(dir / run_files::kAlphaCum);
    r.ac_t = ac.column("t_s"), r.ac = ac.column("alpha_cum");
  }
  if (fs::exists(dir / run_files::kHistograms)) {
    const CsvTable h = read_csv_table(dir / run_files::kHistograms);
    const auto t = h.column("t_s"), x = h.column("x_center_m"), f = h.column("f_per_m");
    for (std::size_t k = 0; k < t.size(); ++k) {
      if (r.hists.empty() || r.hists.back().t_s != t[k]) r.hists.push_back({t[k], {}, {}});
      r.hists.back().x_m.push_back(x[k]);
      r.hists.back().f_per_m.push_back(f[k]);
    }
  }
  if (fs::exists(dir / run_files::kImpacts)) {
    const CsvTable im = read_csv_table(dir / run_files::kImpacts);
    const auto t = im.column("t_start_s"), v = im.column("normal_speed_m_s"), k0 = im.column("ke_before_J"), k1 = im.column("ke_after_J");
    const auto wall = im.text_column("wall");
    for (std::size_t k = 0; k < t.size(); ++k) r.impacts.push_back({t[k], v[k], k0[k], k1[k], wall_index(wall[k])});
  }
  std::ifstream mf(dir / run_files::kManifest);
  const auto m = nlohmann::json::parse(mf);
  if (m.contains("reaction") && !m["reaction"]["t_alpha_cum_0.5_s"].is_null()) r.t05_s = m["reaction"]["t_alpha_cum_0.5_s"];
  const std::string end = m.value("end_reason", "");
  r.grows_past_end = end.rfind("horizon reached", 0) == 0 && end.find("every particle ignited") == std::string::npos;
  for (double t : r.t_ig) r.ignited += std::isfinite(t);
  return r;
}

}  // namespace millviz
