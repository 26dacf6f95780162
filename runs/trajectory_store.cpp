#include "trajectory_store.h"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "hash.h"
#include "io.h"
#include "serial.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

std::string file_digest(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return sha256_hex(ss.str());
}


TrajectoryNeeds merged(TrajectoryNeeds a, const TrajectoryNeeds& b) {
  a.energy = a.energy || b.energy;
  if (a.thresholds_m.empty()) a.t_relax_s = b.t_relax_s;
  else if (!b.thresholds_m.empty()) a.t_relax_s = std::min(a.t_relax_s, b.t_relax_s);
  a.thresholds_m.insert(a.thresholds_m.end(), b.thresholds_m.begin(), b.thresholds_m.end());
  a.snapshot_steps.insert(a.snapshot_steps.end(), b.snapshot_steps.begin(), b.snapshot_steps.end());
  a.frame_steps.insert(a.frame_steps.end(), b.frame_steps.begin(), b.frame_steps.end());
  if (b.frame_every > 0) a.frame_every = b.frame_every;
  return a;
}

}  // namespace

// SHA-256 of this executable and of the C, C++, maths, GCC and OpenMP runtime libraries it has loaded:
// the determinism contract is "same scene, same seed, same binary", and those libraries' code (libm's
// exp and sqrt, libgomp's scheduling) is part of what computes the bits, so a cached trajectory is reused
// only by the binary and runtime that recorded it.
const std::string& binary_digest() {
  static const std::string d = [] {
    std::string all = "exe=" + file_digest("/proc/self/exe");
    std::set<std::string> libs;
    std::ifstream maps("/proc/self/maps");
    for (std::string line; std::getline(maps, line);) {
      const auto slash = line.find('/');
      if (slash == std::string::npos) continue;
      const std::string path = line.substr(slash);
      const std::string name = fs::path(path).filename().string();
      for (const char* lib : {"libc.so", "libm.so", "libstdc++.so", "libgcc_s.so", "libgomp.so"})
        if (name.rfind(lib, 0) == 0) libs.insert(path);
    }
    for (const auto& l : libs) {  // appended piece by piece ("|" + std::string trips GCC 12's -Wrestrict)
      all += '|';
      all += fs::path(l).filename().string();
      all += '=';
      all += file_digest(l);
    }
    return sha256_hex(all);
  }();
  return d;
}

TrajectoryStore::EntryLock::EntryLock(const fs::path& entry, bool wait) : path_(entry.string() + ".lock") {
  // The holder removes the lock file when it is done (while still holding it), so a process that waited
  // may have locked a removed file: the lock counts only when the path still names the locked file
  // (same device and inode); otherwise open the path again and retry.
  for (;;) {
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw OutputError(path_.string() + ": cannot create the cache lock: " + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      if (!wait) {  // another process holds it: leave it alone (its lock file is its own)
        ::close(fd_);
        fd_ = -1;
        return;
      }
      if (!waited_)  // another process records this trajectory: wait for it, then use what it saved
        std::fprintf(stderr, "millviz: waiting for another millviz process recording %s\n", entry.string().c_str());
      waited_ = true;
      while (::flock(fd_, LOCK_EX) != 0)
        if (errno != EINTR) {
          const int e = errno;
          ::close(fd_);
          fd_ = -1;
          throw OutputError(path_.string() + ": cannot lock: " + std::strerror(e));
        }
    }
    struct stat held {}, named {};
    if (::fstat(fd_, &held) == 0 && ::stat(path_.c_str(), &named) == 0 && held.st_dev == named.st_dev &&
        held.st_ino == named.st_ino)
      return;
    ::close(fd_);  // the file we locked was removed by its previous holder: take the current one
    fd_ = -1;
  }
}

TrajectoryStore::EntryLock::~EntryLock() {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());  // while holding the lock: a waiter that locked this file sees it gone and retries
  ::close(fd_);             // releases the lock
}

void TrajectoryStore::describe(const fs::path& entry, const Scene& s, long steps) {
  char when[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  std::ostringstream j;
  j << "{\"scene\": \"" << s.name << "\", \"seed\": " << s.seed << ", \"reading\": \"" << s.reading
    << "\", \"simulated_time_s\": " << fmt_sig(static_cast<double>(steps) * s.dt_s, 9) << ", \"last_use\": \"" << when
    << "\", \"last_use_unix\": " << now << "}\n";
  write_file_atomic(entry.string() + ".json", j.str());
}

bool TrajectoryStore::remove_entry(const fs::path& entry) {
  EntryLock lock(entry, false);
  if (!lock.held()) return false;
  std::error_code ec;
  fs::remove(entry, ec);
  fs::remove(entry.string() + ".json", ec);
  return true;  // the lock file goes with the lock
}

fs::path TrajectoryStore::default_dir() {
  if (const char* d = std::getenv("MILLVIZ_CACHE_DIR"); d && *d) return d;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return fs::path(x) / "millviz";
  if (const char* h = std::getenv("HOME"); h && *h) return fs::path(h) / ".cache" / "millviz";
  return fs::path(".cache") / "millviz";
}

double TrajectoryStore::cached_seconds(const Scene& s) const {
  if (!enabled()) return 0;
  const fs::path f = file_for(s);
  if (auto it = held_.find(f.string()); it != held_.end()) return static_cast<double>(it->second->steps()) * s.dt_s;
  std::ifstream in(f.string() + ".json");
  if (!in || !fs::exists(f)) return 0;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);  // describe()'s; unreadable: none
  return j.is_object() && j.contains("simulated_time_s") && j["simulated_time_s"].is_number() ? j["simulated_time_s"].get<double>() : 0.0;
}

fs::path TrajectoryStore::file_for(const Scene& s) const {
  const std::string key =
      sha256_hex(mechanical_input_hash(s) + "|impact_gap_m=" + fmt(s.impact_gap_m) + "|binary=" + binary_digest());
  return dir_ / (key.substr(0, 24) + ".traj");
}

TrajectoryStore::Found TrajectoryStore::find(const Scene& s, TrajectoryNeeds needs, const fs::path& fallback,
                                             int threads, bool reuse) {
  Found f;
  f.file = enabled() ? file_for(s) : fallback;
  if (enabled()) {
    ensure_writable_dir(f.file.parent_path());
    f.lock = std::make_unique<EntryLock>(f.file);  // one writer per entry; the others wait and reuse it
  }
  f.source = "simulated by this run";
  auto adopt = [&](std::unique_ptr<Trajectory> t, const std::string& src) {
    std::string why;
    if (t->serves(needs, &why)) {
      f.trajectory = std::move(t);
      f.trajectory->add_future_needs(needs);
      f.source = src;
    } else {
      f.note = "cached trajectory " + f.file.string() + " not used: " + why + "; re-simulated";
      needs = merged(t->needs(), needs);
    }
  };
  if (auto it = held_.find(f.file.string()); reuse && enabled() && it != held_.end()) {
    auto t = std::move(it->second);
    held_.erase(it);
    adopt(std::move(t), "cache");
  } else if (reuse && fs::exists(f.file)) {
    try {
      adopt(Trajectory::load(f.file, s, threads), enabled() ? "cache" : "checkpoint");
    } catch (const CorruptFileError& e) {
      f.note = std::string(e.what()) + "; re-simulated";
      std::cerr << "millviz: " << f.note << "\n";
    }
  }
  if (!f.trajectory) f.trajectory = std::make_unique<Trajectory>(s, needs, threads);
  if (enabled()) describe(f.file, s, f.trajectory->steps());  // its last use
  return f;
}

}  // namespace millviz
