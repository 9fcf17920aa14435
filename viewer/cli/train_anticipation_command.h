// `unscene train segmentation|completion`: the two learned parts of the anticipation
// mapper (agent/anticipation.h), each with its log and model card beside the model.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace unscene {

void add_anticipation_train_commands(CLI::App* train, const std::string& command_line);

}  // namespace unscene
