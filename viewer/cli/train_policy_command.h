// `unscene train policy`: the navigation policies (agent/policy.h) by PPO, optionally warm
// started by imitation, on one process or as DD-PPO workers (`--workers N`, the rendezvous
// variables, or mpirun); a log per update and a model card, with the policy measured on
// held-out episodes against a baseline that needs no learning.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace unscene {

void add_policy_train_command(CLI::App* train, const std::string& command_line);

}  // namespace unscene
