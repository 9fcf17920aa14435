// H.264 video through libav and libx264: yuv420p, fragmented MP4 (the first frame a
// fragment of its own, then a fragment per keyframe, a keyframe every second). The header
// and each fragment reach the file as soon as they are muxed, so a file cut short (a killed
// run) still plays up to its last fragment. The file is written under a temporary name,
// `<path>.tmp.<pid>.mp4`, and renamed on close(); on error nothing is left under the final
// name, and `run --resume` removes the temporaries of processes that are gone. Every libav
// object is owned by an RAII wrapper; libav errors are reported with their text.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "render/map_image.h"

namespace unscene {

struct VideoSettings {
  int fps = 10;
  int crf = 23;
  std::string preset = "superfast";
  int threads = 1;
  // Encode on a background thread, so that drawing the next frame overlaps encoding this
  // one; write() then only queues (a few frames deep) and close() reports any error.
  bool background = true;
};

// The x264 presets, fastest first.
const std::vector<std::string>& x264_presets();
// Throws UsageError naming the option (--fps, --crf, --preset) when a setting is out of
// range: fps in [1, 120], crf in [0, 51], a preset x264 knows. VideoWriter checks too, so
// an encoder is never opened with settings it would refuse part way.
void check_video_settings(const VideoSettings& settings);

class VideoWriter {
 public:
  // Width and height must be even. Throws Error naming the path on failure.
  VideoWriter(const std::filesystem::path& path, int width, int height,
              const VideoSettings& settings = {});
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  void write(const Image& frame);
  void write(Image&& frame);
  // A frame the encoder is done with (stale pixels, the video's size), or an empty image:
  // drawing the next frame into it reuses its memory (Rasterizer::draw(frame, out)).
  Image spare();
  // Drains the encoder, writes the trailer and moves the file into place.
  void close();
  int frames() const { return frames_; }

 private:
  struct State;
  struct Queue;
  void encode(const Image& frame);
  // Hands every packet the encoder has ready to the muxer.
  void drain();
  std::unique_ptr<State> state_;
  std::unique_ptr<Queue> queue_;
  std::filesystem::path path_;
  std::filesystem::path temporary_;
  std::vector<Image> spares_;  // without a queue: frames written, ready for reuse
  int frames_ = 0;
  bool closed_ = false;
};

// What a decoder sees in a video file (for tests and checks).
struct VideoInfo {
  std::string codec;
  std::string pixel_format;
  int width = 0;
  int height = 0;
  int frames = 0;  // decoded frames
};
VideoInfo probe_video(const std::filesystem::path& path);

}  // namespace unscene
