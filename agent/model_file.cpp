#include "agent/model_file.h"

#include <filesystem>
#include <sstream>

namespace unscene::model_file {
namespace {

// Archive keys may not hold dots.
std::string key_of(std::string name) {
  for (char& ch : name)
    if (ch == '.') ch = '~';
  return name;
}

// The net's tensors under flat keys (prefix and name); in half precision, which the net then
// holds too (what is saved is what runs), or as they are.
enum class Precision { half, full };
void write_tensors(torch::nn::Module& net, const std::string& prefix,
                   torch::serialize::OutputArchive& archive,
                   Precision precision = Precision::half) {
  torch::NoGradGuard no_grad;
  const bool half = precision == Precision::half;
  for (auto& p : net.named_parameters()) {
    torch::Tensor t = p.value().detach();
    if (half) {
      t = t.to(torch::kHalf);
      p.value().copy_(t);
    }
    archive.write(key_of(prefix + p.key()), t);
  }
  for (auto& b : net.named_buffers()) {
    torch::Tensor t = b.value();
    if (half && t.is_floating_point()) {
      t = t.to(torch::kHalf);
      b.value().copy_(t);
    }
    archive.write(key_of(prefix + b.key()), t, /*is_buffer=*/true);
  }
}

// A checkpoint's weights: flat keys under this prefix rather than torch's module tree, whose
// TorchScript cannot name a submodule after a Python keyword (the segmenter's "global").
const std::string kCheckpointWeights = "net.";

}  // namespace

void save(const std::vector<std::pair<std::string, torch::nn::Module*>>& parts,
          const std::string& kind, const nlohmann::json& config, const std::string& path) {
  torch::serialize::OutputArchive archive;
  archive.write("kind", c10::IValue(kind));
  archive.write("config", c10::IValue(config.dump()));
  for (const auto& [prefix, module] : parts) write_tensors(*module, prefix, archive);
  const std::string temp = path + ".tmp";
  try {
    archive.save_to(temp);
  } catch (const std::exception& e) {
    throw Error(path + ": cannot write (" + first_line(e.what()) + ")");
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) throw Error(path + ": cannot write: " + ec.message());
}

void save(torch::nn::Module& net, const std::string& kind, const nlohmann::json& config,
          const std::string& path) {
  save({{"", &net}}, kind, config, path);
}

nlohmann::json open(const std::string& path, const std::string& kind,
                    torch::serialize::InputArchive& archive) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error(path + ": no such model file");
  try {
    archive.load_from(path);
  } catch (const std::exception& e) {  // c10::Error, and TorchScript's own parse errors
    throw Error(path + ": not an unscene model file (" + first_line(e.what()) + ")");
  }
  c10::IValue stored_kind, config;
  if (!archive.try_read("kind", stored_kind) || !stored_kind.isString() ||
      !archive.try_read("config", config) || !config.isString())
    throw Error(path + ": not an unscene model file (no kind and config)");
  return parse_header(stored_kind.toStringRef(), config.toStringRef(), kind, path);
}

void load_into(torch::nn::Module& net, torch::serialize::InputArchive& archive,
               const std::string& path, const std::string& prefix) {
  torch::NoGradGuard no_grad;
  auto fill = [&](const std::string& name, torch::Tensor& target, bool buffer) {
    torch::Tensor stored;
    if (!archive.try_read(key_of(prefix + name), stored, buffer))
      throw Error(path + ": has no " + (buffer ? "buffer " : "parameter ") + prefix + name +
                  " (weights of another architecture)");
    if (stored.sizes() != target.sizes()) {
      std::ostringstream msg;
      msg << path << ": " << prefix << name << " has shape " << stored.sizes()
          << ", the model expects " << target.sizes();
      throw Error(msg.str());
    }
    target.copy_(stored.to(target.dtype()));
  };
  for (auto& p : net.named_parameters()) fill(p.key(), p.value(), false);
  for (auto& b : net.named_buffers()) fill(b.key(), b.value(), true);
}

void save_checkpoint(torch::nn::Module& net, torch::optim::Adam& optimizer, int epoch,
                     const std::string& path, const std::string& extra) {
  torch::serialize::OutputArchive archive;
  if (!extra.empty()) archive.write("extra", c10::IValue(extra));
  write_tensors(net, kCheckpointWeights, archive, Precision::full);
  torch::serialize::OutputArchive optimizer_archive;
  optimizer.save(optimizer_archive);
  archive.write("optimizer", optimizer_archive);
  archive.write("epoch", c10::IValue(static_cast<int64_t>(epoch)));
  try {
    archive.save_to(path + ".tmp");
  } catch (const std::exception& e) {
    throw Error(path + ": cannot write the checkpoint (" + first_line(e.what()) + ")");
  }
  std::error_code ec;
  std::filesystem::rename(path + ".tmp", path, ec);
  if (ec) throw Error(path + ": cannot write the checkpoint: " + ec.message());
}

int load_checkpoint(torch::nn::Module& net, torch::optim::Adam& optimizer, const std::string& path,
                    std::string* extra) {
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    c10::IValue stored;
    if (extra && archive.try_read("extra", stored) && stored.isString())
      *extra = stored.toStringRef();
    torch::Tensor first;
    const auto parameters = net.named_parameters();
    if (parameters.is_empty() ||
        archive.try_read(key_of(kCheckpointWeights + parameters.begin()->key()), first)) {
      load_into(net, archive, path, kCheckpointWeights);  // in place: memory formats kept
    } else {
      // A checkpoint written before the flat keys, as torch's module tree. Loading replaces
      // the parameters' storage: keep each one's memory format (the nets keep their
      // convolution weights channels-last, nets::use_channels_last).
      std::vector<at::MemoryFormat> formats;
      for (const auto& p : net.parameters()) formats.push_back(p.suggest_memory_format());
      net.load(archive);
      torch::NoGradGuard no_grad;
      auto loaded = net.parameters();
      for (size_t i = 0; i < loaded.size() && i < formats.size(); ++i)
        loaded[i].set_data(loaded[i].contiguous(formats[i]));
    }
    torch::serialize::InputArchive optimizer_archive;
    archive.read("optimizer", optimizer_archive);
    optimizer.load(optimizer_archive);
    c10::IValue epoch;
    archive.read("epoch", epoch);
    return static_cast<int>(epoch.toInt());
  } catch (const Error&) {
    throw;                             // names the file already
  } catch (const std::exception& e) {  // c10::Error, and TorchScript's own parse errors
    throw Error(path + ": cannot resume from this checkpoint (" + first_line(e.what()) + ")");
  }
}

}  // namespace unscene::model_file
