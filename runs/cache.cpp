// `millviz cache list` and `millviz cache clean` (docs/outputs.md "Trajectory cache, reaction replay and
// resumption"): what the trajectory cache holds, and removing entries safely while other millviz
// processes use it (an entry whose lock another process holds is left alone).
#include "cache.h"

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "io.h"
#include "run.h"
#include "trajectory_store.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {
struct Entry {
  fs::path file;
  std::uintmax_t bytes = 0;
  std::time_t last_use = 0;  // from its description, else the file's modification time
  nlohmann::json info;       // its description (<entry>.json), empty when it has none
};

std::vector<Entry> entries(const fs::path& dir) {
  std::vector<Entry> v;
  if (!fs::is_directory(dir)) return v;
  for (const auto& de : fs::directory_iterator(dir)) {
    if (de.path().extension() != ".traj") continue;
    Entry e;
    e.file = de.path();
    e.bytes = fs::file_size(e.file);
    e.last_use = std::chrono::system_clock::to_time_t(std::chrono::file_clock::to_sys(fs::last_write_time(e.file)));
    const fs::path j = e.file.string() + ".json";
    if (fs::exists(j)) {
      try {
        e.info = nlohmann::json::parse(read_file(j));
        e.last_use = e.info.value("last_use_unix", static_cast<std::int64_t>(e.last_use));
      } catch (const std::exception&) {
        e.info = nullptr;  // an unreadable description: listed as unknown
      }
    }
    v.push_back(std::move(e));
  }
  std::sort(v.begin(), v.end(), [](const Entry& a, const Entry& b) { return a.last_use > b.last_use; });
  return v;
}

std::string when(std::time_t t) {
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%d %H:%M", std::gmtime(&t));
  return b;
}
}  // namespace

int cache_list_command() {
  const fs::path dir = TrajectoryStore::default_dir();
  const auto v = entries(dir);
  std::uintmax_t total = 0;
  std::printf("cache %s: %zu trajectories\n", dir.string().c_str(), v.size());
  std::printf("%-30s %-16s %5s %-8s %12s %10s  %s\n", "entry", "scene", "seed", "reading", "simulated[s]", "size[MB]", "last use (UTC)");
  for (const auto& e : v) {
    total += e.bytes;
    const bool known = e.info.is_object();
    std::printf("%-30s %-16s %5s %-8s %12s %10.1f  %s\n", e.file.filename().string().c_str(),
                known ? e.info.value("scene", "?").c_str() : "?", known ? std::to_string(e.info.value("seed", 0)).c_str() : "?",
                known ? e.info.value("reading", "?").c_str() : "?",
                known ? fmt_sig(e.info.value("simulated_time_s", 0.0), 6).c_str() : "?", static_cast<double>(e.bytes) / 1e6,
                when(e.last_use).c_str());
  }
  std::printf("total %.1f MB\n", static_cast<double>(total) / 1e6);
  return kOk;
}

int cache_clean_command(double older_than_days, bool all) {
  if (!all && !(older_than_days >= 0))
    throw SceneError("cache clean: say --all or --older-than DAYS (DAYS >= 0)");
  const fs::path dir = TrajectoryStore::default_dir();
  const std::time_t now = std::time(nullptr);
  int removed = 0, busy = 0;
  std::uintmax_t freed = 0;
  for (const auto& e : entries(dir)) {
    if (!all && static_cast<double>(now - e.last_use) < older_than_days * 86400.0) continue;
    if (TrajectoryStore::remove_entry(e.file)) ++removed, freed += e.bytes;
    else {
      ++busy;
      std::printf("kept %s: another millviz process is using it\n", e.file.filename().string().c_str());
    }
  }
  std::printf("cache %s: removed %d trajectories (%.1f MB)%s\n", dir.string().c_str(), removed, static_cast<double>(freed) / 1e6,
              busy ? (", kept " + std::to_string(busy) + " in use").c_str() : "");
  return kOk;
}

}  // namespace millviz
