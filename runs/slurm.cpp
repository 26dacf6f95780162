// A plan's tasks as a Slurm array job (docs/clusters.md "On a cluster"): the sbatch file and its submission.
// The file holds only what the flags give (partition, time, CPUs per task, the %M throttle), the plan's
// folder and the millviz binary, both by absolute path; nothing else of a site.
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "batch.h"
#include "ensemble.h"
#include "io.h"

namespace millviz {

namespace fs = std::filesystem;

namespace {

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') q.append("'\\''");
    else q.push_back(c);
  }
  q.push_back('\'');
  return q;
}

// Slurm reads #SBATCH lines word by word and expands %-patterns in file names.
void check_sbatch_path(const fs::path& p, const std::string& what) {
  const std::string s = p.string();
  for (char c : s)
    if (c == '%' || std::isspace(static_cast<unsigned char>(c)) || c == '"' || c == '\'' || c == '\\') {
      std::string msg = what + " \"" + s + "\" contains ";
      if (std::isspace(static_cast<unsigned char>(c))) msg.append("whitespace");
      else msg.append("the character ").push_back(c);
      msg.append(", which an sbatch file cannot hold in a log path; accepted: a path without spaces, quotes, '\\' and '%'");
      throw SceneError(msg);
    }
}

}  // namespace

void check_slurm_options(const SlurmOptions& o) {
  static const std::regex partition("[A-Za-z0-9_.,-]+");
  // minutes, minutes:seconds, hours:minutes:seconds, days-hours, days-hours:minutes, days-hours:minutes:seconds
  static const std::regex time("[0-9]+|[0-9]+:[0-9]{1,2}|[0-9]+:[0-9]{1,2}:[0-9]{1,2}|[0-9]+-[0-9]{1,2}|[0-9]+-[0-9]{1,2}:[0-9]{1,2}|"
                               "[0-9]+-[0-9]{1,2}:[0-9]{1,2}:[0-9]{1,2}|UNLIMITED|INFINITE");
  if (!o.partition.empty() && !std::regex_match(o.partition, partition))
    throw SceneError("--partition \"" + o.partition + "\" is not a partition name; accepted: letters, digits, '_', '.', '-' (',' between several)");
  if (!o.time.empty() && !std::regex_match(o.time, time))
    throw SceneError("--time \"" + o.time + "\" is not a Slurm time; accepted: minutes, minutes:seconds, hours:minutes:seconds, days-hours, "
                     "days-hours:minutes or days-hours:minutes:seconds (for example 30, 2:00:00, 1-12)");
  if (o.cpus_per_task < 1 || o.cpus_per_task > 256)
    throw SceneError("--cpus-per-task " + std::to_string(o.cpus_per_task) + " is out of range; accepted range: 1 <= value <= 256");
  if (o.max_running < 0 || o.max_running > 100000)
    throw SceneError("--max-running " + std::to_string(o.max_running) + " is out of range; accepted range: 1 <= value <= 100000");
}

std::string array_spec(const std::vector<int>& indices) {
  std::string s;
  for (std::size_t i = 0; i < indices.size();) {
    std::size_t j = i;
    while (j + 1 < indices.size() && indices[j + 1] == indices[j] + 1) ++j;
    if (!s.empty()) s.push_back(',');
    s.append(std::to_string(indices[i]));
    if (j > i) s.append("-").append(std::to_string(indices[j]));
    i = j + 1;
  }
  return s;
}

std::string sbatch_text(const EnsemblePlan& plan, const SlurmOptions& o, const std::vector<int>& indices) {
  const fs::path dir = fs::absolute(plan.dir).lexically_normal();
  const fs::path exe = fs::canonical("/proc/self/exe");
  check_sbatch_path(dir, "the plan's folder");
  std::string name = dir.filename().string();
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') c = '_';
  std::ostringstream s;
  s << "#!/bin/sh\n"
    << "# millviz " MILLVIZ_VERSION ": tasks of " << (dir / "plan.json").string() << " as a Slurm array job, one array index per\n"
    << "# task (docs/clusters.md \"On a cluster\"). The binary and the folder must be at these paths on every node.\n"
    << "# Submit: sbatch <this file>. When it has ended: millviz collect " << dir.string() << "\n"
    << "#SBATCH --job-name=millviz-" << name << "\n"
    << "#SBATCH --array=" << array_spec(indices);
  if (o.max_running > 0) s << '%' << o.max_running;
  s << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=" << o.cpus_per_task << "\n";
  if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time.empty()) s << "#SBATCH --time=" << o.time << "\n";
  s << "#SBATCH --output=" << (dir / "logs" / "task-%a.log").string() << "\n"
    << "#SBATCH --open-mode=append\n"
    << shell_quote(exe.string()) << " task " << shell_quote(dir.string()) << " \"$SLURM_ARRAY_TASK_ID\" --threads " << o.cpus_per_task << "\n"
    << "status=$?\n"
    << "echo \"millviz task $SLURM_ARRAY_TASK_ID: exit status $status\"\n"
    << "exit $status\n";
  if (!indices.empty() && indices.back() > 1000)
    std::fprintf(stderr, "millviz: note: the array's largest index is %d; Slurm's default MaxArraySize (1001) allows indices up to 1000\n",
                 indices.back());
  return s.str();
}

std::string submit_sbatch(const fs::path& file) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error(std::string("cannot start sbatch: ") + std::strerror(errno));
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("cannot start sbatch: ") + std::strerror(errno));
  if (pid == 0) {
    dup2(fds[1], 1), dup2(fds[1], 2);
    close(fds[0]), close(fds[1]);
    const std::string f = file.string();
    execlp("sbatch", "sbatch", "--parsable", f.c_str(), static_cast<char*>(nullptr));
    std::fprintf(stderr, "cannot run sbatch: %s (is Slurm installed and on PATH?)\n", std::strerror(errno));
    _exit(127);
  }
  close(fds[1]);
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) != 0;) {
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  close(fds[0]);
  int st = 0;
  while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  const int code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  // --parsable: "<job id>" or "<job id>;<cluster>", possibly after warnings
  const std::string last = out.substr(out.rfind('\n') == std::string::npos ? 0 : out.rfind('\n') + 1);
  const std::string id = last.substr(0, last.find(';'));
  if (code != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw std::runtime_error("sbatch " + file.string() + " failed (exit status " + std::to_string(code) + "): " + out +
                             "; the file is written, submit it with sbatch where Slurm is");
  return id;
}

int SlurmExecutor::run(const std::vector<double>& costs, const JobFn&) {
  std::vector<int> jobs(costs.size());
  for (std::size_t k = 0; k < jobs.size(); ++k) jobs[k] = static_cast<int>(k);
  write_file_atomic(file_, sbatch_for_(jobs));
  if (submit_) job_id_ = submit_sbatch(file_);
  return 0;  // the jobs run on the cluster; `millviz collect` reports them
}

}  // namespace millviz
