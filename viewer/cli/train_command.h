// `unscene train collect|mapper|point`: shortest-path training data, and the paper's mapper
// and point predictor trained on it, each model with its log and model card beside it.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace unscene {

void add_train_command(CLI::App& app, const std::string& command_line);

}  // namespace unscene
