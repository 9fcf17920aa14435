// Model files, shared by every network of agent/: a LibTorch archive holding the model's
// kind, its config as JSON, and its parameters and buffers in half precision (to keep the
// shipped weights small). Internal to agent/; nothing outside it includes LibTorch.
#pragma once

#include <torch/torch.h>

#include <nlohmann/json.hpp>

#include <string>

#include "agent/model_header.h"
#include "sim/error.h"

namespace unscene::model_file {

// Writes atomically (a temporary name, then a rename). The live module is rounded to the
// stored precision too, so that it and its file give identical outputs.
void save(torch::nn::Module& net, const std::string& kind, const nlohmann::json& config,
          const std::string& path);
// Extra named modules stored under a prefix in the same archive (a model made of parts).
void save(const std::vector<std::pair<std::string, torch::nn::Module*>>& parts,
          const std::string& kind, const nlohmann::json& config, const std::string& path);

// Opens a model file and checks its kind (any kind if empty); returns its config with
// "kind" added. Throws Error naming the file: missing, not a model file, another kind.
nlohmann::json open(const std::string& path, const std::string& kind,
                    torch::serialize::InputArchive& archive);

// Fills the module's parameters and buffers (under `prefix`) from the archive; a missing
// or misshapen tensor is an Error naming the file.
void load_into(torch::nn::Module& net, torch::serialize::InputArchive& archive,
               const std::string& path, const std::string& prefix = "");

// Training checkpoints: the module's weights at full precision, the optimiser's state, the
// epochs done and an optional string of the trainer's own, written atomically. Loading
// returns the epochs done; a checkpoint that does not fit is an Error naming the file.
void save_checkpoint(torch::nn::Module& net, torch::optim::Adam& optimizer, int epoch,
                     const std::string& path, const std::string& extra = "");
int load_checkpoint(torch::nn::Module& net, torch::optim::Adam& optimizer, const std::string& path,
                    std::string* extra = nullptr);

}  // namespace unscene::model_file
