// The trajectory store (docs/outputs.md "Trajectory cache, reaction replay and resumption"): cached trajectories in one folder, keyed by the
// mechanical inputs, the impact gap (it defines the ignition candidates) and the binary; and the
// trajectories one command holds in memory between its runs (table1, figures). The folder is chosen by
// the caller and passed in; the core (sim/) knows nothing of it.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "scene.h"
#include "trajectory.h"

namespace millviz {

// SHA-256 of this executable and the runtime libraries that compute its bits (a cache entry, a study's provenance).
const std::string& binary_digest();

class TrajectoryStore {
 public:
  // `dir` empty: no cache; a run then keeps its resumable state in its own folder (`fallback` below).
  explicit TrajectoryStore(std::filesystem::path dir) : dir_(std::move(dir)) {}
  // $MILLVIZ_CACHE_DIR, else $XDG_CACHE_HOME/millviz, else $HOME/.cache/millviz, else ./.cache/millviz.
  static std::filesystem::path default_dir();

  bool enabled() const { return !dir_.empty(); }
  const std::filesystem::path& dir() const { return dir_; }
  // Cache file of a scene's trajectory (store enabled).
  std::filesystem::path file_for(const Scene& s) const;

  // An exclusive lock on one cache entry (flock on <entry>.lock), held while a process may write it; the
  // lock file is removed when the lock is released.
  class EntryLock {
   public:
    explicit EntryLock(const std::filesystem::path& entry, bool wait = true);  // waits for another holder
    bool held() const { return fd_ >= 0; }  // false only when constructed with wait = false and another holds it
    ~EntryLock();
    EntryLock(const EntryLock&) = delete;
    EntryLock& operator=(const EntryLock&) = delete;
    bool waited() const { return waited_; }

   private:
    std::filesystem::path path_;  // <entry>.lock
    int fd_ = -1;
    bool waited_ = false;
  };

  struct Found {
    std::unique_ptr<EntryLock> lock;         // held until the run has saved the entry (cache only)
    std::unique_ptr<Trajectory> trajectory;  // never null
    std::filesystem::path file;              // where it is saved: the cache entry or `fallback`
    std::string source;                      // "cache", "checkpoint" or "simulated by this run"
    std::string note;                        // why a stored trajectory was not used
  };
  // A held or saved trajectory that serves `needs` (its future needs extended by them), else a new one
  // whose needs also cover what the unusable stored one had. `reuse` false: always a new one.
  Found find(const Scene& s, TrajectoryNeeds needs, const std::filesystem::path& fallback, int threads, bool reuse);
  // What `millviz cache list` shows of an entry: <entry>.json beside it, rewritten when a run uses or
  // saves it (scene, seed, reading, simulated time, last use).
  static void describe(const std::filesystem::path& entry, const Scene& s, long steps);
  // Removes an entry (trajectory and description) unless another process holds its lock; false then.
  static bool remove_entry(const std::filesystem::path& entry);

  // Simulated time [s] that a held or stored trajectory of `s` has (0: none); for estimates only.
  double cached_seconds(const Scene& s) const;

  // Keeps a trajectory in memory for the next find() of this process.
  void hold(const std::filesystem::path& file, std::unique_ptr<Trajectory> t) { held_[file.string()] = std::move(t); }
  // Drops a held trajectory (its memory) once no later run needs it.
  void forget(const std::filesystem::path& file) { held_.erase(file.string()); }

 private:
  std::filesystem::path dir_;
  std::map<std::string, std::unique_ptr<Trajectory>> held_;
};

}  // namespace millviz
