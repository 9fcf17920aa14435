#include "viewer/video/render_episode.h"

#include <cstdio>
#include <optional>

#include "render/map_image.h"
#include "sim/error.h"
#include "sim/io.h"
#include "viewer/run/record.h"
#include "viewer/run/run_driver.h"
#include "viewer/run/run_files.h"
#include "viewer/video/composer.h"
#include "viewer/video/rasterizer.h"
#include "viewer/video/video_writer.h"

namespace unscene {

Composer::ViewReader recorded_views(const std::filesystem::path& episode_dir,
                                    RecordFileReader read) {
  if (!read)
    read = [](const std::filesystem::path& path) -> std::optional<std::string> {
      std::error_code ec;
      if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;
      return read_file(path);
    };
  return [episode_dir, read = std::move(read)](int step) {
    return read(episode_dir / "rgb" / step_png(step));
  };
}

std::optional<PlannerRun> run_planner(const std::filesystem::path& run_dir) {
  const std::filesystem::path path = run_dir / "run.json";
  return planner_run_of(parse_run_file(read_file(path), path.string()), path.string());
}

void check_video_options(const VideoOptions& o) {
  if (o.scale < 1 || o.scale > 8)
    throw UsageError("--scale must lie in [1, 8], not " + std::to_string(o.scale));
  check_video_settings(VideoSettings{o.fps, o.crf, o.preset, o.threads});
}

int render_episode(const std::filesystem::path& run_dir, const std::string& episode_id,
                   const VideoOptions& o, const House* house,
                   const std::filesystem::path& out_dir) {
  const std::filesystem::path dir = run_dir / "episodes" / episode_id;
  const std::filesystem::path out = out_dir.empty() ? dir : out_dir;
  check_video_options(o);
  const EpisodeRecord record = load_record(dir);
  std::optional<TopDownMaps> own;
  if (record.topdown) {
    own = load_recorded_topdown(dir, *record.topdown);
  } else if (!house) {
    throw Error(dir.string() + ": the record is of house '" + record.episode.scene_id +
                "' and no house was given");
  }
  ComposerSettings settings;
  settings.scale = o.scale;
  settings.planner = o.planner;
  settings.layout = o.layout;
  // Only the occupancy panel needs to know the run's navigator.
  if (o.layout.has(Panel::occupancy)) settings.planner_run = run_planner(run_dir);
  make_directories(out);
  Composer composer = own ? Composer(nullptr, *own, record, settings, recorded_views(dir))
                          : Composer(*house, record, settings);
  Rasterizer rasterizer;
  VideoWriter video(out / "video.mp4", composer.width(), composer.height(),
                    VideoSettings{o.fps, o.crf, o.preset, o.threads});
  for (int i = 0; i < composer.frame_count(); ++i) {
    Image frame = video.spare();
    rasterizer.draw(composer.describe(i), frame);
    if (o.frames) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%04d.png", i);
      write_png(frame, out / name);
    }
    video.write(std::move(frame));
  }
  video.close();
  return composer.frame_count();
}

int render_episode(const std::filesystem::path& run_dir, const std::string& episode_id,
                   const VideoOptions& options, const std::filesystem::path& out_dir) {
  const EpisodeRecord record = load_run_record(run_dir, episode_id);
  if (record.topdown) return render_episode(run_dir, episode_id, options, nullptr, out_dir);
  const HouseSet houses(run_houses_dir(run_dir));
  return render_episode(run_dir, episode_id, options, &houses.get(record.episode.scene_id),
                        out_dir);
}

}  // namespace unscene
