// `unscene eval`: every preset run on the same episodes (each an ordinary, viewable run
// directory under OUT/runs/, resumed on a rerun), then the paper's tables from them:
// Table 1 (SPL, success), Table 2 (the mappers) and the point error, as Markdown, CSV and
// LaTeX (docs/eval.md).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace unscene {

void add_eval_command(CLI::App& app, const std::string& command_line);

}  // namespace unscene
