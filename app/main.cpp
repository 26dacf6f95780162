// millviz command line (CLI11; the commands in app/cli_*.cpp, their bodies in runs/). `millviz run01 ...`
// is shorthand for `millviz run run01 ...`.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "cli.h"
#include "gl_context.h"
#include "io.h"
#include "run.h"
#include "scene.h"
#include "serial.h"
#include "simulation.h"

using namespace millviz;

namespace {
// `millviz <scene> ...` is `millviz run <scene> ...` for an embedded scene or a scene file; anything else
// that is not a command is an unknown command (nullopt, after saying so).
std::optional<std::vector<std::string>> with_shorthand(std::vector<std::string> args, const CLI::App& app) {
  if (args.empty() || args[0].rfind("-", 0) == 0 || args[0] == "help") return args;
  std::string list;
  for (const auto* c : app.get_subcommands({})) {
    if (c->get_name() == args[0]) return args;
    list += (list.empty() ? "" : ", ") + c->get_name();
  }
  const auto& names = embedded_scene_names();
  const std::string& a = args[0];
  if (std::find(names.begin(), names.end(), a) == names.end() && a.find('/') == std::string::npos &&
      !(a.size() > 5 && a.compare(a.size() - 5, 5, ".toml") == 0)) {
    std::fprintf(stderr, "millviz: unknown command \"%s\"; commands: %s; or an embedded scene (millviz list) or a .toml scene file "
                         "as short for millviz run\n", a.c_str(), list.c_str());
    return std::nullopt;
  }
  args.insert(args.begin(), "run");
  return args;
}

// The command's body, its errors turned into exit codes (runs/run.h `ExitCode`) and one line on stderr.
int run_guarded(const std::function<int()>& body) {
  try {
    set_default_gl_backend(gl_backend_from_name(cli::gl_option()));
    return body();
  } catch (const SceneError& e) {
    std::cerr << "millviz: " << e.what() << "\n";
    return kBadInput;
  } catch (const CorruptFileError& e) {
    std::cerr << "millviz: " << e.what() << "\n";
    return kBadInput;
  } catch (const WriteError& e) {
    std::cerr << "millviz: " << e.what() << " (the files written before it are intact)\n";
    return kRuntimeFailure;
  } catch (const OutputError& e) {
    std::cerr << "millviz: " << e.what() << "\n";
    return kBadInput;
  } catch (const UnstableSchemeError& e) {
    std::cerr << "millviz: " << e.what() << "\n";
    return kRefused;
  } catch (const std::exception& e) {
    std::cerr << "millviz: error: " << e.what() << "\n";
    return kRuntimeFailure;
  }
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"millviz: DEM of one ball and powder in a SPEX 8000 vial, with a mechanically activated "
               "self-sustaining reaction (Cincotti et al. 2020)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(MILLVIZ_VERSION));
  cli::Commands commands;
  try {
    cli::add_run_commands(app, commands);
    cli::add_figures_command(app, commands);
    cli::add_table1_command(app, commands);
    cli::add_ensemble_commands(app, commands);
    cli::add_tool_commands(app, commands);
    cli::add_study_command(app, commands);
  } catch (const SceneError& e) {  // the embedded scenes' reading could not be read
    std::cerr << "millviz: " << e.what() << "\n";
    return kRuntimeFailure;
  }
  const auto args = with_shorthand(std::vector<std::string>(argv + 1, argv + argc), app);
  if (!args) return kBadInput;
  std::vector<std::string> cargs = {argv[0]};
  cargs.insert(cargs.end(), args->begin(), args->end());
  std::vector<char*> cv;
  for (auto& a : cargs) cv.push_back(a.data());
  try {
    app.parse(static_cast<int>(cv.size()), cv.data());
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kBadInput;
  }
  for (const auto& c : commands)
    if (*c.app) return run_guarded(c.run);
  return kOk;
}
