// `millviz report` (docs/report.md): one HTML page over the outputs folder, to open in a browser.
// It reads what the other commands wrote (table1.csv and the run folders, figures/, ensemble/, run01's
// video) and writes DIR/report/index.html and the video's poster frame. The page is offline: every link
// is relative, into the outputs folder beside it, and it has no script, font or style sheet from
// elsewhere (one inline style). What is missing is said where it would be, with the command that makes it.
#include "report.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <initializer_list>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "figures.h"
#include "git_revision.h"
#include "image.h"
#include "plot.h"
#include "io.h"
#include "run.h"
#include "run_folder.h"
#include "scene.h"
#include "video.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

std::string esc(std::string_view s) {  // HTML text and attribute values
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

// A relative URL from the report folder to `target`, '/'-separated, unsafe bytes percent-encoded.
std::string url(const fs::path& target, const fs::path& report_dir) {
  const fs::path r = fs::relative(fs::weakly_canonical(target), fs::weakly_canonical(report_dir));
  std::string o;
  bool first = true;
  for (const auto& part : r) {
    if (!first) o += '/';
    first = false;
    for (unsigned char c : part.string()) {
      if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') o += static_cast<char>(c);
      else {
        char b[4];
        std::snprintf(b, sizeof b, "%%%02X", c);
        o += b;
      }
    }
  }
  return o;
}

// Markdown as millviz writes it (index.md, validate.md, ensemble.md): headings, pipe tables, paragraphs,
// `code`, **bold**, [links](x) and ![images](x) with paths relative to the markdown's folder.
class Markdown {
 public:
  Markdown(fs::path md_dir, fs::path report_dir, int heading_shift)
      : md_dir_(std::move(md_dir)), report_dir_(std::move(report_dir)), shift_(heading_shift) {}

  std::string inline_html(std::string_view s) const {
    std::string o;
    for (std::size_t i = 0; i < s.size();) {
      if (s[i] == '`') {
        const auto e = s.find('`', i + 1);
        if (e != std::string_view::npos) {
          o += "<code>" + esc(s.substr(i + 1, e - i - 1)) + "</code>";
          i = e + 1;
          continue;
        }
      }
      if (s.compare(i, 2, "**") == 0) {
        const auto e = s.find("**", i + 2);
        if (e != std::string_view::npos) {
          o += "<strong>" + inline_html(s.substr(i + 2, e - i - 2)) + "</strong>";
          i = e + 2;
          continue;
        }
      }
      const bool image = s.compare(i, 2, "![") == 0;
      if (image || s[i] == '[') {
        const std::size_t t0 = i + (image ? 2 : 1);
        const auto te = s.find("](", t0);
        const auto ue = te == std::string_view::npos ? te : s.find(')', te + 2);
        if (ue != std::string_view::npos) {
          const std::string text(s.substr(t0, te - t0)), target(s.substr(te + 2, ue - te - 2));
          const std::string href = link(target);
          if (image) o += "<img src=\"" + esc(href) + "\" alt=\"" + esc(text) + "\">";
          else o += "<a href=\"" + esc(href) + "\">" + inline_html(text) + "</a>";
          i = ue + 1;
          continue;
        }
      }
      o += esc(std::string_view(&s[i], 1));
      ++i;
    }
    return o;
  }

  std::string html(const std::string& md) const {
    std::istringstream in(md);
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    std::string o, para;
    auto flush = [&] {
      if (!para.empty()) o += "<p>" + inline_html(para) + "</p>\n";
      para.clear();
    };
    for (std::size_t k = 0; k < lines.size(); ++k) {
      const std::string& l = lines[k];
      if (l.empty()) {
        flush();
        continue;
      }
      if (l[0] == '#') {
        flush();
        const std::size_t level = l.find_first_not_of('#');
        const int h = std::min(6, static_cast<int>(level) + shift_);
        o += "<h" + std::to_string(h) + ">" + inline_html(l.substr(std::min(l.size(), level + 1))) + "</h" +
             std::to_string(h) + ">\n";
        continue;
      }
      if (l[0] == '|') {
        flush();
        o += "<div class=\"scroll\"><table>\n";
        bool head = true;
        for (; k < lines.size() && !lines[k].empty() && lines[k][0] == '|'; ++k) {
          const auto cells = split_row(lines[k]);
          if (!cells.empty() && cells[0].find_first_not_of("-: ") == std::string::npos) continue;  // |---|
          o += "<tr>";
          for (const auto& c : cells) o += (head ? "<th>" : "<td>") + inline_html(c) + (head ? "</th>" : "</td>");
          o += "</tr>\n";
          head = false;
        }
        --k;
        o += "</table></div>\n";
        continue;
      }
      para += (para.empty() ? "" : " ") + l;
    }
    flush();
    return o;
  }

 private:
  static std::vector<std::string> split_row(const std::string& l) {
    std::vector<std::string> c;
    std::string cur;
    for (std::size_t i = 1; i < l.size(); ++i) {
      if (l[i] == '|') {
        const auto a = cur.find_first_not_of(' '), b = cur.find_last_not_of(' ');
        c.push_back(a == std::string::npos ? "" : cur.substr(a, b - a + 1));
        cur.clear();
      } else {
        cur += l[i];
      }
    }
    return c;
  }
  std::string link(const std::string& target) const {
    if (target.empty() || target[0] == '#' || target.find("://") != std::string::npos) return target;
    return url(md_dir_ / target, report_dir_);
  }
  fs::path md_dir_, report_dir_;
  int shift_;
};

nlohmann::json read_json(const fs::path& p) {
  try {
    return nlohmann::json::parse(read_file(p));
  } catch (const std::exception&) {
    return nlohmann::json();
  }
}

std::string parameter(const nlohmann::json& m, const std::string& key) {
  if (m.contains("parameters"))
    for (const auto& p : m["parameters"])
      if (p.value("key", "") == key) return p["value"].is_string() ? p["value"].get<std::string>() : p["value"].dump();
  return "";
}

std::string str(const nlohmann::json& m, const char* key) {
  if (!m.contains(key) || m[key].is_null()) return "";
  return m[key].is_string() ? m[key].get<std::string>() : m[key].dump();
}

// The commands that make what is missing, for this outputs folder.
struct Commands {
  fs::path out;
  bool default_out = true;
  std::string with(const std::string& cmd, const fs::path& sub) const {
    if (default_out) return "millviz " + cmd;
    std::string c = "millviz " + cmd + " --out " + (sub.empty() ? out : out / sub).string();
    if (cmd.find("--seeds") != std::string::npos && cmd.rfind("figures", 0) == 0) c += " --ensemble " + (out / "ensemble").string();
    return c;
  }
};

struct RunFolderInfo {
  std::string group, name;  // the folder relative to the outputs folder ("run04/", "figures/runs/run04/"), the run
  fs::path dir;
  nlohmann::json manifest;
};

class Report {
 public:
  Report(fs::path out, fs::path report_dir, Commands cmds)
      : out_(std::move(out)), dir_(std::move(report_dir)), cmd_(std::move(cmds)) {}

  void missing(const std::string& what, const std::string& command) {
    missing_.push_back({what, command});
    body_ << "<p class=\"missing\">Not made yet: " << esc(what) << ". Make it with <code>" << esc(command) << "</code>.</p>\n";
  }

  void table1() {
    body_ << "<section id=\"table1\"><h2>Table 1</h2>\n";
    const fs::path csv = out_ / "table1.csv";
    if (!fs::exists(csv)) {
      missing("Table 1 (" + csv.filename().string() + ")", cmd_.with("table1", ""));
      body_ << "</section>\n";
      return;
    }
    const CsvTable t = read_csv_table(csv);  // by its header's column names (output/run_folder.h)
    body_ << "<p>From <a href=\"" << esc(url(csv, dir_)) << "\">table1.csv</a>: the sixteen runs of the paper's Table 1, "
             "with the embedded scenes' seed (times [s] at which alpha_cum reaches 0.1, 0.5, 0.9; – where it does not).</p>\n"
             "<div class=\"scroll\"><table id=\"t1\">\n<tr><th>run</th><th>ν [Hz]</th><th>k [1/s]</th><th>d<sub>ig</sub> [m]</th>"
             "<th>α<sub>min</sub></th><th>t(α<sub>cum</sub> = 0.1) [s]</th><th>t(0.5) [s]</th><th>t(0.9) [s]</th>"
             "<th>final α<sub>cum</sub></th><th>ignited</th><th>wall [s]</th><th>trajectory</th><th>end</th></tr>\n";
    auto num = [](const std::string& v, const char* f) {
      if (v.empty()) return std::string("–");
      char b[32];
      std::snprintf(b, sizeof b, f, std::stod(v));
      return std::string(b);
    };
    const char* names[] = {"run", "nu_hz", "k_per_s", "d_ig_m", "alpha_min", "t_alpha_cum_0.1_s", "t_alpha_cum_0.5_s",
                           "t_alpha_cum_0.9_s", "alpha_cum_final", "ignited", "wall_time_s", "trajectory", "end_reason"};
    std::vector<std::vector<std::string>> col;
    for (const char* n : names) col.push_back(t.text_column(n));
    for (std::size_t k = 0; k < t.rows(); ++k) {
      auto c = [&](int i) { return col[static_cast<std::size_t>(i)][k]; };
      const fs::path m = out_ / c(0) / run_files::kManifest;
      const std::string run = fs::exists(m) ? "<a href=\"" + esc(url(m, dir_)) + "\">" + esc(c(0)) + "</a>" : esc(c(0));
      body_ << "<tr><td>" << run << "</td><td>" << esc(c(1)) << "</td><td>" << esc(c(2)) << "</td><td>" << esc(num(c(3), "%.0e"))
            << "</td><td>" << esc(c(4)) << "</td><td>" << num(c(5), "%.4f") << "</td><td>" << num(c(6), "%.4f") << "</td><td>"
            << num(c(7), "%.4f") << "</td><td>" << num(c(8), "%.4f") << "</td><td>" << esc(c(9)) << "</td><td>"
            << num(c(10), "%.1f") << "</td><td>" << esc(c(11)) << "</td><td class=\"small\">" << esc(c(12)) << "</td></tr>\n";
    }
    body_ << "</table></div>\n</section>\n";
  }

  // Figures 2-6 of one seed (figures/), then the figures over seeds (figures/seeds-<reading>/) if any.
  void figures() {
    body_ << "<section id=\"figures\"><h2>Figures 2–6</h2>\n";
    const fs::path fdir = out_ / "figures";
    const auto captions = figure_captions(fdir / "index.md");
    if (fs::exists(fdir / "index.md"))
      body_ << "<p>From <a href=\"" << esc(url(fdir / "index.md", dir_)) << "\">figures/index.md</a> (the embedded scenes' seed; index.md \"Seeds\" names any other drawn).</p>\n";
    for (const auto& recipe : figure_recipes()) {
      const int n = recipe.number;
      const std::string stem = "fig" + std::to_string(n);
      body_ << "<figure id=\"fig" << n << "\">\n<h3>Figure " << n << "</h3>\n";
      if (!fs::exists(fdir / (stem + ".png"))) {
        missing("Figure " + std::to_string(n) + " (" + recipe.title + ")", cmd_.with("figures " + std::to_string(n), "figures"));
        body_ << "</figure>\n";
        continue;
      }
      const auto c = captions.find(n);
      const std::string caption = c != captions.end() ? c->second : "Figure " + std::to_string(n) + ": " + recipe.title + ".";
      image_with_links(fdir, stem, caption, "figures " + std::to_string(n), "figures");
      body_ << "</figure>\n";
    }
    std::vector<fs::path> seed_dirs;
    if (fs::is_directory(fdir))
      for (const auto& e : fs::directory_iterator(fdir))
        if (e.is_directory() && e.path().filename().string().rfind("seeds-", 0) == 0) seed_dirs.push_back(e.path());
    std::sort(seed_dirs.begin(), seed_dirs.end());
    for (const auto& sd : seed_dirs) {
      const std::string reading = sd.filename().string().substr(6);
      body_ << "<h3>Over seeds, " << esc(reading) << " reading</h3>\n<p>From <a href=\"" << esc(url(sd / "index.md", dir_))
            << "\">" << esc(sd.filename().string()) << "/index.md</a>: median (line) and 5–95 % band over the seeds.</p>\n";
      const auto cap = figure_captions(sd / "index.md");
      for (const char* stem : {"fig3_seeds", "fig4b_seeds", "fig5_seeds", "fig6_seeds"}) {
        if (!fs::exists(sd / (std::string(stem) + ".png"))) continue;
        const int n = stem[3] - '0';
        const auto c = cap.find(n);
        body_ << "<figure>\n";
        image_with_links(sd, stem, c != cap.end() ? c->second : std::string(stem), "figures " + std::to_string(n) + " --seeds 8", "figures");
        body_ << "</figure>\n";
      }
    }
    if (seed_dirs.empty())
      body_ << "<p class=\"note\">No figures over seeds yet (<code>" << esc(cmd_.with("figures all --seeds 8", "figures"))
            << "</code> draws them from an ensemble).</p>\n";
    body_ << "</section>\n";
  }

  void video() {
    body_ << "<section id=\"video\"><h2>Video of run 1</h2>\n";
    const fs::path rdir = out_ / "run01";
    const nlohmann::json m = read_json(rdir / run_files::kManifest);
    std::string file = run_files::video("run01");
    if (m.contains("images") && m["images"].contains("video")) file = m["images"]["video"].value("file", file);
    const fs::path mp4 = rdir / file;
    if (!fs::exists(mp4)) {
      missing("the video of run 1 (run01/" + file + ")", cmd_.with("run01 --video", "run01"));
      body_ << "</section>\n";
      return;
    }
    VideoInfo info;
    std::string poster;
    try {
      info = probe_video(mp4);
      // the poster: the video's last frame (the end of the run), as a PNG beside the page
      const Image last = decode_video_frame(mp4, std::max(0L, info.frame_count - 1));
      write_png(dir_ / "run01_poster.png", last);
      poster = "run01_poster.png";
    } catch (const std::exception& e) {
      body_ << "<p class=\"missing\">The video could not be read: " << esc(e.what()) << ".</p>\n";
    }
    bool listed = false;
    if (m.contains("outputs"))
      for (const auto& o : m["outputs"]) listed = listed || o == file;
    body_ << "<video id=\"run01-video\" controls preload=\"metadata\" width=\"" << (info.width > 0 ? info.width : 1280) << "\""
          << (poster.empty() ? "" : " poster=\"" + poster + "\"") << " data-duration-s=\"" << fmt(info.duration_s) << "\">"
          << "<source src=\"" << esc(url(mp4, dir_)) << "\" type=\"video/mp4\">Your browser does not play H.264 MP4; "
          << "<a href=\"" << esc(url(mp4, dir_)) << "\">download the video</a>.</video>\n";
    body_ << "<p><a href=\"" << esc(url(mp4, dir_)) << "\">run01/" << esc(file) << "</a>: " << info.frame_count << " frames, "
          << info.width << "×" << info.height << ", " << fmt_sig(info.frame_rate_hz, 4) << " frames/s, "
          << fmt_sig(info.duration_s, 4) << " s (" << esc(info.codec) << ", " << esc(info.pixel_format) << "). ";
    if (m.contains("images") && m["images"].contains("video"))
      body_ << "One frame per " << fmt_sig(m["images"]["video"].value("frame_interval_s", 0.0), 4)
            << " s simulated; colour = conversion degree α (blue 0, red 1). ";
    if (!listed && !m.is_null())
      body_ << "The run folder's manifest is from a later command that did not write the video (it does not list "
            << esc(file) << "); the video is from an earlier <code>millviz run01 --video</code>.";
    body_ << "</p>\n</section>\n";
  }

  // The claims rows (validation/claims.h) as a table: one row per claim, one column per reading; the
  // primary definition in bold, the alternatives below it.
  static std::string claims_table(const std::vector<ClaimRow>& rows) {
    std::vector<std::string> readings, ids;
    for (const auto& r : rows) {
      if (std::find(readings.begin(), readings.end(), r.reading) == readings.end()) readings.push_back(r.reading);
      if (std::find(ids.begin(), ids.end(), r.id) == ids.end()) ids.push_back(r.id);
    }
    std::ostringstream o;
    o << "<table class=\"claims\"><thead><tr><th>claim</th><th>the paper's words</th><th>rule</th>";
    for (const auto& rd : readings) o << "<th>" << esc(rd) << " reading</th>";
    o << "</tr></thead><tbody>\n";
    for (const auto& id : ids) {
      const auto first = std::find_if(rows.begin(), rows.end(), [&](const ClaimRow& r) { return r.id == id; });
      o << "<tr><td>" << esc(first->claim) << "</td><td>&ldquo;" << esc(first->quote) << "&rdquo; <small>(" << esc(first->where)
        << ")</small></td><td>" << esc(first->rule) << "</td>";
      for (const auto& rd : readings) {
        o << "<td>";
        for (const auto& r : rows) {
          if (r.id != id || r.reading != rd) continue;
          for (const auto& v : r.values)
            o << (v.primary ? "<strong>" : "<br>") << esc(v.definition) << ": " << esc(v.text) << "; " << esc(v.verdict)
              << (v.primary ? "</strong>" : "");
          if (!r.note.empty()) o << "<br><small>(" << esc(r.note) << ")</small>";
        }
        o << "</td>";
      }
      o << "</tr>\n";
    }
    o << "</tbody></table>\n";
    return o.str();
  }

  void validation() {
    body_ << "<section id=\"validation\"><h2>Checks against the paper</h2>\n";
    const fs::path v = out_ / "figures" / "claims.json";
    if (fs::exists(v)) {
      body_ << "<p>From <a href=\"" << esc(url(v, dir_)) << "\">figures/claims.json</a> (written by the last <code>millviz figures</code>: "
            << "one seed, or over seeds with <code>--seeds N</code>; the number of seeds is in each measurement; "
            << "<a href=\"" << esc(url(out_ / "figures" / "validate.md", dir_)) << "\">validate.md</a>).</p>\n"
            << claims_table(read_claims_json(v));
    } else {
      missing("the validation table (figures/claims.json)", cmd_.with("figures all", "figures"));
    }
    const fs::path e = out_ / "ensemble" / "ensemble.md";
    body_ << "<h3 id=\"ensemble\">Over seeds (ensemble)</h3>\n";
    if (fs::exists(e)) {
      body_ << "<p>From <a href=\"" << esc(url(e, dir_)) << "\">ensemble/ensemble.md</a>; data:";
      for (const char* f : {"ensemble_runs.csv", "ensemble_summary.csv", "ensemble_pooled.csv"})
        if (fs::exists(e.parent_path() / f)) body_ << " <a href=\"" << esc(url(e.parent_path() / f, dir_)) << "\">" << f << "</a>";
      std::string md = strip_title(read_file(e));
      md = md.substr(0, md.find("\n## The paper's claims"));  // the claims come from claims.json below
      body_ << ".</p>\n" << Markdown(e.parent_path(), dir_, 2).html(md);
      const fs::path cj = e.parent_path() / "claims.json";
      if (fs::exists(cj)) body_ << "<h3>The paper's claims over the seeds</h3>\n" << claims_table(read_claims_json(cj));
      else missing("the claims over the seeds (ensemble/claims.json, written since the claims module)", "millviz collect " + (out_ / "ensemble").string());
      alpha_min_figure(e.parent_path());
    } else {
      missing("the ensemble over seeds (ensemble/ensemble.md)", cmd_.with("ensemble table1 --seeds 8", "ensemble"));
    }
    body_ << "</section>\n";
  }

  // The alpha_min claim's picture of an ensemble that holds run 1's companion (docs/claims.md "α_min's effect, measured").
  void alpha_min_figure(const fs::path& ensemble_dir) {
    if (!fs::exists(ensemble_dir / "plots" / "alpha_min_effect.png")) return;
    body_ << "<figure>\n";
    image_with_links(ensemble_dir / "plots", "alpha_min_effect",
                     "alpha_min's effect beside nu's and d_ig's: t(alpha_cum = 0.5) from the first ignition per seed (run 1 and its "
                     "companion at alpha_min = 0.05 share each seed's trajectory).",
                     "ensemble table1 validation/scenes/run01_alpha_min_0.05.toml --seeds 16 --reading both", "ensemble",
                     {".png", ".svg", ".pdf"});
    body_ << "</figure>\n";
  }
  // Each study folder under out/study/ (millviz study's default): its study.md, and links to its plots.
  void studies() {
    body_ << "<section id=\"studies\"><h2>Studies</h2>\n";
    std::vector<fs::path> dirs;
    if (fs::is_directory(out_ / "study"))
      for (const auto& e : fs::directory_iterator(out_ / "study"))
        if (fs::exists(e.path() / "study.md")) dirs.push_back(e.path());
    std::sort(dirs.begin(), dirs.end());
    if (dirs.empty())
      body_ << "<p class=\"note\">No study yet (<code>millviz study validation/studies/&lt;name&gt;.toml</code> writes "
               "<code>out/study/&lt;name&gt;/</code>; docs/studies.md).</p>\n";
    for (const auto& d : dirs) {
      body_ << "<h3>" << esc(d.filename().string()) << "</h3>\n<p>From <a href=\"" << esc(url(d / "study.md", dir_))
            << "\">study/" << esc(d.filename().string()) << "/study.md</a>; data: <a href=\"" << esc(url(d / "study.csv", dir_))
            << "\">study.csv</a>.</p>\n" << Markdown(d, dir_, 2).html(strip_title(read_file(d / "study.md")));
      std::vector<fs::path> plots;
      if (fs::is_directory(d / "plots"))
        for (const auto& e : fs::directory_iterator(d / "plots"))
          if (e.path().extension() == ".png") plots.push_back(e.path());
      std::sort(plots.begin(), plots.end());
      if (plots.empty()) continue;
      body_ << "<p>Plots (PNG; SVG and PDF beside each):";
      for (const auto& pl : plots) body_ << " <a href=\"" << esc(url(pl, dir_)) << "\">" << esc(pl.stem().string()) << "</a>";
      body_ << "</p>\n";
    }
    body_ << "</section>\n";
  }

  void provenance() {
    body_ << "<section id=\"provenance\"><h2>Provenance of the runs</h2>\n"
             "<p>From each run folder's manifest.json (every parameter with its unit is there): <code>&lt;run&gt;/</code> "
             "are Table 1's (or <code>millviz run</code>'s), <code>figures/runs/</code> the figures'. Input hash: SHA-256 of "
             "all resolved parameters (first 12 digits; the whole in the tooltip).</p>\n";
    std::vector<RunFolderInfo> runs;
    for (const auto& n : embedded_scene_names())
      if (n.rfind("run", 0) == 0 && fs::exists(out_ / n / run_files::kManifest))
        runs.push_back({n + "/", n, out_ / n, read_json(out_ / n / run_files::kManifest)});
    const fs::path fr = out_ / "figures" / "runs";
    if (fs::is_directory(fr)) {
      std::vector<fs::path> d;
      for (const auto& e : fs::directory_iterator(fr))
        if (fs::exists(e.path() / run_files::kManifest)) d.push_back(e.path());
      std::sort(d.begin(), d.end());
      for (const auto& p : d)
        runs.push_back({"figures/runs/" + p.filename().string() + "/", p.filename().string(), p, read_json(p / run_files::kManifest)});
    }
    if (runs.empty()) {
      body_ << "<p class=\"note\">No single-run folders (Table 1 or figures) yet.</p>\n";
    } else {
      body_ << "<div class=\"scroll\"><table>\n<tr><th>folder</th><th>run</th><th>version</th><th>git revision</th>"
               "<th>input hash</th><th>reading</th><th>seed</th><th>wall time [s]</th><th>end reason</th><th>trajectory</th></tr>\n";
      for (const auto& r : runs) {
        const auto& m = r.manifest;
        const std::string hash = str(m, "input_hash");
        std::string wall = "";
        if (m.contains("wall_time_s") && m["wall_time_s"].is_number()) wall = fmt_sig(m["wall_time_s"].get<double>(), 3);
        body_ << "<tr><td>" << esc(r.group) << "</td><td><a href=\"" << esc(url(r.dir / run_files::kManifest, dir_)) << "\">"
              << esc(r.name) << "</a></td><td>" << esc(str(m, "version")) << "</td><td><code>" << esc(str(m, "git_revision"))
              << "</code></td><td><code title=\"" << esc(hash) << "\">" << esc(hash.substr(0, 12)) << "</code></td><td>"
              << esc(unquote(parameter(m, "contacts.reading"))) << "</td><td>" << esc(parameter(m, "integration.seed"))
              << "</td><td>" << wall << "</td><td class=\"small\">" << esc(str(m, "end_reason")) << "</td><td class=\"small\">"
              << esc(m.contains("trajectory") ? str(m["trajectory"], "source") : "") << "</td></tr>\n";
      }
      body_ << "</table></div>\n";
    }
    ensemble_provenance();
    body_ << "</section>\n";
  }

  std::string page() const {
    std::ostringstream o;
    o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
         "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>millviz report</title>\n"
         "<link rel=\"icon\" href=\"data:,\">\n<style>\n"
         "body{font-family:'DejaVu Sans',sans-serif;max-width:1200px;margin:0 auto;padding:0 16px 48px;color:#222;line-height:1.4}\n"
         "h1{margin-bottom:0}h2{border-bottom:1px solid #ccc;margin-top:2em}nav a{margin-right:1em}\n"
         "table{border-collapse:collapse;font-size:0.85em;margin:0.5em 0}th,td{border:1px solid #ccc;padding:2px 6px;"
         "text-align:left;vertical-align:top}th{background:#f2f2f2}.scroll{overflow-x:auto}\n"
         "img,video{max-width:100%;height:auto}img.fig{width:calc(var(--w,100%) * 1.6)}figure{margin:1em 0}"
         "figcaption{font-size:0.9em;color:#444}\n"
         ".missing{background:#fff4e0;border-left:4px solid #e0a030;padding:4px 8px}.note{color:#555}.small{font-size:0.85em}\n"
         "code{background:#f4f4f4;padding:0 2px}#t1 td:not(.small){white-space:nowrap}#t1 td.small{min-width:24em}\n"
         // print (A4): no navigation, a figure never split over pages and never taller than one, tables whole
         "@page{size:A4;margin:12mm}\n"
         "@media print{body{max-width:none;padding:0;font-size:9pt}nav{display:none}h2{break-before:page;margin-top:0}section:first-of-type>h2{break-before:auto}"
         "figure{break-inside:avoid}img{max-height:240mm;object-fit:contain}img.fig{width:var(--w,100%)}video{display:none}"
         "a{color:inherit;text-decoration:none}.scroll{overflow:visible}table{font-size:7pt;break-inside:auto}"
         "tr{break-inside:avoid}}\n</style>\n</head>\n<body>\n";
    o << "<h1>millviz report</h1>\n<p class=\"note\">millviz " MILLVIZ_VERSION " (" MILLVIZ_GIT_REVISION
         "), over the outputs folder that holds this page's report/ folder. Paper: Cincotti, Traversari, Pia and Delogu, "
         "<i>Adv. Mater. Sci. Eng.</i> 2020, 8032985.</p>\n"
         "<nav><a href=\"#table1\">Table 1</a><a href=\"#figures\">Figures</a><a href=\"#video\">Video</a>"
         "<a href=\"#validation\">Checks</a><a href=\"#ensemble\">Seeds</a><a href=\"#studies\">Studies</a>"
         "<a href=\"#provenance\">Provenance</a></nav>\n";
    if (!missing_.empty()) {
      o << "<section id=\"missing\"><h2>Not made yet</h2>\n<ul>\n";
      for (const auto& [what, command] : missing_) o << "<li>" << esc(what) << ": <code>" << esc(command) << "</code></li>\n";
      o << "</ul>\n</section>\n";
    }
    o << body_.str() << "</body>\n</html>\n";
    return o.str();
  }

  std::size_t missing_count() const { return missing_.size(); }

 private:
  static std::string unquote(const std::string& s) {
    return s.size() >= 2 && s.front() == '"' && s.back() == '"' ? s.substr(1, s.size() - 2) : s;
  }
  static std::string strip_title(const std::string& md) {  // the markdown's own "# Title" line: the page has its heading
    if (md.rfind("# ", 0) == 0) {
      const auto e = md.find('\n');
      return e == std::string::npos ? "" : md.substr(e + 1);
    }
    return md;
  }
  // "## Figure N" sections of an index.md: the caption paragraph (the one after the image)
  static std::map<int, std::string> figure_captions(const fs::path& index) {
    std::map<int, std::string> c;
    if (!fs::exists(index)) return c;
    std::istringstream in(read_file(index));
    int current = 0;
    for (std::string l; std::getline(in, l);) {
      if (l.rfind("## Figure ", 0) == 0) {
        current = std::atoi(l.c_str() + 10);
        continue;
      }
      if (current && !l.empty() && l[0] != '!' && l.rfind("Files:", 0) != 0 && !c.count(current)) c[current] = l;
    }
    return c;
  }
  // A figure's printed width [cm] from its PNG's at kFigurePpi (figures/plot.h); 0 when it is not a
  // column's width (an older millviz's PNG).
  static double printed_width_cm(const fs::path& png) {
    int w = 0, h = 0;
    if (!image_size(png, w, h)) return 0;
    const double cm = w / kFigurePpi * 2.54;
    return std::abs(cm - kSingleColumnCm) < 0.02 || std::abs(cm - kDoubleColumnCm) < 0.02 ? cm : 0;
  }
  // A figure's PNG with links to its files `exts`; a file missing among them is listed as not made, with
  // `command` (in `sub`) to make it.
  void image_with_links(const fs::path& dir, const std::string& stem, const std::string& caption, const std::string& command,
                        const fs::path& sub, std::initializer_list<const char*> exts = {".png", ".svg", ".pdf", ".csv"}) {
    const double cm = printed_width_cm(dir / (stem + ".png"));
    body_ << "<a href=\"" << esc(url(dir / (stem + ".png"), dir_)) << "\"><img class=\"fig\" src=\"" << esc(url(dir / (stem + ".png"), dir_))
          << "\" alt=\"" << esc(stem) << "\"";
    if (cm > 0) body_ << " style=\"--w:" << fmt_sig(cm, 3) << "cm\"";  // its size in print, 1.6 times that on screen
    body_ << "></a>\n<figcaption>" << esc(caption) << "<br>Files:";
    std::vector<std::string> absent;
    for (const char* ext : exts) {
      const fs::path f = dir / (stem + ext);
      if (fs::exists(f)) body_ << " <a href=\"" << esc(url(f, dir_)) << "\">" << esc(stem + ext) << "</a>";
      else absent.push_back(stem + ext);
    }
    body_ << "</figcaption>\n";
    for (const auto& a : absent) missing(a + " (the figure was drawn by an older millviz, which did not write it)", cmd_.with(command, sub));
  }
  void ensemble_provenance() {
    const fs::path runs = out_ / "ensemble" / "runs";
    body_ << "<h3>Ensemble members</h3>\n";
    if (!fs::is_directory(runs)) {
      body_ << "<p class=\"note\">No ensemble yet (<code>" << esc(cmd_.with("ensemble table1 --seeds 8", "ensemble")) << "</code>).</p>\n";
      return;
    }
    struct Agg {
      std::set<int> seeds;
      std::set<std::string> versions, revisions, ends;
      std::size_t hashes = 0;
      double wall = 0;
      fs::path first;
    };
    std::map<std::pair<std::string, std::string>, Agg> by;  // reading, run
    std::set<std::string> hash_set;
    for (const auto& rd : fs::directory_iterator(runs)) {
      if (!rd.is_directory()) continue;
      for (const auto& sd : fs::directory_iterator(rd.path())) {
        if (!sd.is_directory() || sd.path().filename().string().rfind("seed", 0) != 0) continue;
        const int seed = std::atoi(sd.path().filename().string().c_str() + 4);
        for (const auto& run : fs::directory_iterator(sd.path())) {
          const fs::path mf = run.path() / run_files::kManifest;
          if (!fs::exists(mf)) continue;
          const auto m = read_json(mf);
          Agg& a = by[{rd.path().filename().string(), run.path().filename().string()}];
          if (a.first.empty() || seed < *a.seeds.begin()) a.first = mf;
          a.seeds.insert(seed);
          a.versions.insert(str(m, "version"));
          a.revisions.insert(str(m, "git_revision"));
          a.ends.insert(str(m, "end_reason"));
          if (hash_set.insert(str(m, "input_hash")).second) ++a.hashes;
          if (m.contains("wall_time_s") && m["wall_time_s"].is_number()) a.wall += m["wall_time_s"].get<double>();
        }
      }
    }
    auto join = [](const std::set<std::string>& s, const char* sep) {
      std::string o;
      for (const auto& x : s) o += (o.empty() ? "" : sep) + x;
      return o;
    };
    body_ << "<p>Per reading and run, over its seeds (folders <code>ensemble/runs/&lt;reading&gt;/seed&lt;s&gt;/&lt;run&gt;/</code>; "
             "the link opens the lowest seed's manifest).</p>\n<div class=\"scroll\"><table>\n<tr><th>reading</th><th>run</th>"
             "<th>seeds</th><th>version</th><th>git revision</th><th>input hashes</th><th>wall time, all seeds [s]</th>"
             "<th>end reasons</th></tr>\n";
    for (const auto& [key, a] : by) {
      std::string seeds;
      for (int s : a.seeds) seeds += (seeds.empty() ? "" : ", ") + std::to_string(s);
      body_ << "<tr><td>" << esc(key.first) << "</td><td><a href=\"" << esc(url(a.first, dir_)) << "\">" << esc(key.second)
            << "</a></td><td>" << esc(seeds) << "</td><td>" << esc(join(a.versions, ", ")) << "</td><td><code>"
            << esc(join(a.revisions, ", ")) << "</code></td><td>" << a.hashes << " (one per seed)</td><td>" << fmt_sig(a.wall, 3)
            << "</td><td class=\"small\">" << esc(join(a.ends, "; ")) << "</td></tr>\n";
    }
    body_ << "</table></div>\n";
  }

  fs::path out_, dir_;
  Commands cmd_;
  std::ostringstream body_;
  std::vector<std::pair<std::string, std::string>> missing_;
};

}  // namespace

int report_command(const std::string& out_dir) {
  const fs::path out = out_dir.empty() ? fs::path("out") : fs::path(out_dir);
  if (!fs::is_directory(out))
    throw SceneError("--out " + out.string() + ": no such folder; it is the outputs folder of table1, figures, ensemble "
                     "and run01 (default out)");
  const fs::path dir = out / "report";
  ensure_writable_dir(dir);
  Commands cmds{out, out_dir.empty() || fs::path(out_dir).lexically_normal() == fs::path("out")};
  Report r(out, dir, cmds);
  r.table1();
  r.figures();
  r.video();
  r.validation();
  r.studies();
  r.provenance();
  write_file_atomic(dir / "index.html", r.page());
  std::printf("wrote %s (%zu item(s) not made yet, listed on the page)\n", (dir / "index.html").string().c_str(), r.missing_count());
  return kOk;
}

}  // namespace millviz
