#include "viewer/video/render_episode.h"

#include <cstdio>

#include "render/map_image.h"
#include "sim/error.h"
#include "sim/io.h"
#include "viewer/video/composer.h"
#include "viewer/video/rasterizer.h"
#include "viewer/run/record.h"
#include "viewer/video/video_writer.h"

namespace unscene {

void check_video_options(const VideoOptions& o) {
  if (o.scale < 1 || o.scale > 8)
    throw UsageError("--scale must lie in [1, 8], not " + std::to_string(o.scale));
  check_video_settings(VideoSettings{o.fps, o.crf, o.preset, o.threads});
}

int render_episode(const std::filesystem::path& run_dir, const std::string& episode_id,
                   const VideoOptions& o, const House& house,
                   const std::filesystem::path& out_dir) {
  const std::filesystem::path dir = run_dir / "episodes" / episode_id;
  const std::filesystem::path out = out_dir.empty() ? dir : out_dir;
  check_video_options(o);
  const EpisodeRecord record = load_record(dir);
  make_directories(out);
  Composer composer(house, record, ComposerSettings{o.scale, 1});
  Rasterizer rasterizer;
  VideoWriter video(out / "video.mp4", composer.width(), composer.height(),
                    VideoSettings{o.fps, o.crf, o.preset, o.threads});
  for (int i = 0; i < composer.frame_count(); ++i) {
    const Image frame = rasterizer.draw(composer.describe(i));
    video.write(frame);
    if (o.frames) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%04d.png", i);
      write_png(frame, out / name);
    }
  }
  video.close();
  return composer.frame_count();
}

}  // namespace unscene
