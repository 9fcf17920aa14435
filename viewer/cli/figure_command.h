// `unscene figure`: the paper's figures (viewer/figures/figures.h) on the command line: `priors`,
// `crops`, `trajectories`, `frame` and `target-point`, each as PDF, SVG and PNG.
#pragma once

#include <CLI/CLI.hpp>

namespace unscene {

void add_figure_command(CLI::App& app);

}  // namespace unscene
