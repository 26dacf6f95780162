// The command line's parts (CLI11): each file adds its subcommands with their flags and what runs when
// one was given; main parses and runs it, turning errors into exit codes (runs/run.h `ExitCode`).
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace millviz::cli {

// A subcommand and its body (called when the subcommand was parsed).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};
using Commands = std::vector<Command>;

// `--gl` on a command that draws with OpenGL: the back end (render/gl_context.h) for this process.
void add_gl_option(CLI::App* c);
const std::string& gl_option();
// The embedded scenes' contact reading (scenes/base.toml), the default of every --reading.
const std::string& scenes_reading();
// "both" -> {design, literal}; otherwise the one reading.
std::vector<std::string> readings_of(const std::string& reading);

void add_run_commands(CLI::App& app, Commands& out);       // run, render (cli_run.cpp)
void add_table1_command(CLI::App& app, Commands& out);     // table1 (cli_table1.cpp)
void add_figures_command(CLI::App& app, Commands& out);    // figures (cli_figures.cpp)
void add_ensemble_commands(CLI::App& app, Commands& out);  // ensemble, task, collect (cli_ensemble.cpp)
void add_tool_commands(CLI::App& app, Commands& out);      // convergence, check, list, bench, report, cache (cli_tools.cpp)
void add_study_command(CLI::App& app, Commands& out);      // study (cli_study.cpp)

}  // namespace millviz::cli
