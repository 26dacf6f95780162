// `millviz report`: one offline HTML page over an outputs folder (docs/report.md). It runs nothing: it
// reads the files other commands wrote and says, with the command, what is missing.
#pragma once

#include <string>

namespace millviz {

// DIR/report/index.html over the outputs folder DIR (default out): Table 1, Figures 2-6, run01's video,
// the checks against the paper, the ensemble, each run's provenance; what is missing, with its command.
int report_command(const std::string& out_dir);

}  // namespace millviz
