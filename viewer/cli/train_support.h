// Pieces shared by the `unscene train` subcommands: metric formatting, the per-epoch log
// beside a model (MODEL.log.jsonl) and a progress bar per epoch.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>
#include <string>

#include "agent/training.h"
#include "sim/io.h"
#include "viewer/cli/progress.h"

namespace unscene {

inline std::string percent(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

inline nlohmann::json map_json(const MapMetrics& m) {
  nlohmann::json j = {
      {"miou", m.miou},
      {"pixel_accuracy", {m.class_accuracy[0], m.class_accuracy[1], m.class_accuracy[2]}},
      {"class_iou", {m.class_iou[0], m.class_iou[1], m.class_iou[2]}},
      {"mean_pixel_accuracy", m.mean_accuracy}};
  if (m.here_precision >= 0) j["room_here"] = {m.here_precision, m.here_recall};
  return j;
}

inline std::string map_line(const MapMetrics& m) {
  return "mIoU " + percent(m.miou) + "  IoU " + percent(m.class_iou[0]) + " / " +
         percent(m.class_iou[1]) + " / " + percent(m.class_iou[2]) + "  pixel accuracy " +
         percent(m.class_accuracy[0]) + " / " + percent(m.class_accuracy[1]) + " / " +
         percent(m.class_accuracy[2]) + " (avg " + percent(m.mean_accuracy) + ")" +
         (m.here_precision < 0 ? ""
                               : "  room here precision " + percent(m.here_precision) + " recall " +
                                     percent(m.here_recall));
}

// The per-epoch log beside the model (MODEL.log.jsonl), rewritten atomically each epoch.
class EpochLog {
 public:
  EpochLog(std::string model, bool resume) : path_(model + ".log.jsonl") {
    std::error_code ec;
    if (resume && std::filesystem::exists(path_, ec)) text_ = read_file(path_);
  }
  void add(const nlohmann::json& line) {
    text_ += line.dump() + "\n";
    write_file_atomic(path_, text_);
  }
  // The last entry (an empty object when there is none): what a resumed run that had no
  // epoch left to train reports.
  nlohmann::json last() const {
    nlohmann::json found = nlohmann::json::object();
    std::istringstream lines(text_);
    for (std::string line; std::getline(lines, line);) {
      nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_object()) found = std::move(j);
    }
    return found;
  }
  // The epochs' seconds over every run the log holds (a resumed training's earlier runs too).
  double epoch_seconds() const {
    double total = 0;
    std::istringstream lines(text_);
    for (std::string line; std::getline(lines, line);) {
      const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_object() && j.contains("seconds") && j["seconds"].is_number())
        total += j["seconds"].get<double>();
    }
    return total;
  }

 private:
  std::string path_;
  std::string text_;
};

// A progress bar per epoch, fed the samples done so far.
class EpochBar {
 public:
  std::function<void(size_t, size_t)> hook() {
    return [this](size_t done, size_t total) {
      if (!bar_) bar_ = std::make_unique<Progress>("epoch", static_cast<long>(total));
      bar_->advance(static_cast<long>(done - seen_));
      seen_ = done;
    };
  }
  void finish() {
    if (bar_) bar_->finish();
    bar_.reset();
    seen_ = 0;
  }

 private:
  std::unique_ptr<Progress> bar_;
  size_t seen_ = 0;
};

}  // namespace unscene
