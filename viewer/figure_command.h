// `unscene figure`: paper figures drawn with Cairo as PDF and SVG (vector) and PNG,
// deterministic and sized for a paper page. So far: `priors`, the paper's Figure 2.
#pragma once

#include <CLI/CLI.hpp>

namespace unscene {

void add_figure_command(CLI::App& app);

}  // namespace unscene
