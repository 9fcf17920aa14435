// `unscene train all --out DIR`: every shipped model trained from nothing, stage by stage
// (houses, shortest-path data, the paper's mappers and point predictors, the anticipation
// mapper's segmentation and completion nets), each stage a run of this executable with its
// own progress bars. A finished stage leaves DIR/stages/NAME.done and is skipped on a
// rerun; an interrupted model resumes from its checkpoint.
#pragma once

#include <CLI/CLI.hpp>

namespace unscene {

void add_train_all_command(CLI::App* train);

}  // namespace unscene
