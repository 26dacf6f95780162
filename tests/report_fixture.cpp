// Test fixture of the browser test (tests/browser_report.py): Figures 2-6, validate.md and the figures over
// seeds (figures/seeds-design/, two identical "seeds") drawn from ONE
// small real run folder (written by `millviz run`), standing in for every run the figure recipes name,
// as the image test does. So the report's figure section (images, SVG, PDF, CSV links) is checked in the
// browser without the minutes that `millviz figures all` takes. Not a millviz command: the figures of a
// real report come from `millviz figures`.
// Usage: millviz_report_fixture <scene file of the run> <run folder> <figures folder>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "claims.h"
#include "figures.h"
#include "io.h"
#include "run_folder.h"

int main(int argc, char** argv) {
  using namespace millviz;
  namespace fs = std::filesystem;
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s <scene file of the run> <run folder> <figures folder>\n", argv[0]);
    return 2;
  }
  try {
    const fs::path run = argv[2], out = argv[3];
    ensure_writable_dir(out);
    const RunData d = load_run(argv[1], run);  // the scene of the run, not the embedded run01
    std::map<std::string, RunData> runs;
    for (const auto& r : figure_recipes())
      for (const auto& n : r.runs) {
        runs[n] = d;
        runs[n].name = n;
      }
    std::ostringstream idx;
    idx << "# millviz figures (test fixture: one small run stands for every run)\n\n";
    for (const auto& r : figure_recipes()) {
      const FigureOutput o = make_figure(r.number, runs, out);
      idx << "## Figure " << r.number << "\n\n![Figure " << r.number << "](fig" << r.number << ".png)\n\n" << o.caption << "\n\nFiles:";
      for (const auto& f : o.files) idx << " [" << f << "](" << f << ")";
      idx << "\n\n";
    }
    write_file_atomic(out / "index.md", idx.str());
    // the claims (validation/claims.h) of the one run standing for every run the claims name
    std::vector<RunRecord> records;
    for (const char* n : {"run01", "run02", "run03", "run04", "run05", "run09", "run16"})
      records.push_back(read_run_record(d.scene, n, static_cast<int>(d.scene.seed), run));
    const auto claims = evaluate_claims(records);
    write_file_atomic(out / "validate.md", "# Checks against the paper\n\nTest fixture: one small run.\n\n" + claims_markdown(claims));
    write_file_atomic(out / "claims.json", claims_json(claims));
    // the figures over seeds (figures/seeds-design/): two "seeds", the run and a copy of it
    std::map<std::string, std::vector<RunData>> seeds;
    for (const auto& [n, r] : runs) seeds[n] = {r, r};
    const fs::path sd = out / "seeds-design";
    ensure_writable_dir(sd);
    std::ostringstream si;
    si << "# millviz figures over 2 seeds, design reading (test fixture)\n\n";
    for (int n : {3, 4, 5, 6}) {
      const FigureOutput o = make_band_figure(n, seeds, sd);
      si << "## Figure " << n << "\n\n![Figure " << n << "](" << o.files[0] << ")\n\n" << o.caption << "\n\n";
    }
    write_file_atomic(sd / "index.md", si.str());
    std::printf("wrote %s (Figures 2-6, index.md, validate.md from %s)\n", out.string().c_str(), run.string().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "report_fixture: %s\n", e.what());
    return 1;
  }
  return 0;
}
