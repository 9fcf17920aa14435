#include "viewer/cli/figure_command.h"

#include <memory>

#include "viewer/cli/cli_options.h"
#include "viewer/figures/figures.h"
#include "viewer/figures/training_curves.h"

namespace unscene {

void add_figure_command(CLI::App& app) {
  CLI::App* figure = app.add_subcommand("figure", "Paper figures as PDF, SVG and PNG (Cairo)");
  figure->require_subcommand(1);

  auto priors = std::make_shared<PriorsFigure>();
  CLI::App* cmd = figure->add_subcommand(
      "priors", "Figure 2: room-type densities with every house's kitchen bottom-left");
  cmd->add_option("--houses", priors->houses, "directory of *.house.json plans")->required();
  cmd->add_option("--out", priors->out, "output directory")->required();
  cmd->add_option("--cells", priors->cells, "density grid cells a side")->capture_default_str();
  cmd->callback([priors] { draw_priors_figure(*priors); });

  auto crops = std::make_shared<CropsFigure>();
  cmd = figure->add_subcommand("crops", "The egocentric ground-truth crops of one pose, per type");
  cmd->add_option("--house", crops->house, "house plan, FILE.house.json")->required();
  cmd->add_option("--position", crops->position,
                  "X,Y,Z on the navmesh (default: a seeded random navigable point)");
  cmd->add_option("--yaw", crops->yaw_deg, "heading in degrees (0 faces -Z, 90 faces -X)")
      ->capture_default_str();
  cmd->add_option("--seed", crops->seed, "seed of the random pose")
      ->capture_default_str()
      ->check(seed_check());
  cmd->add_option("--out", crops->out, "output directory")->required();
  cmd->callback([crops] { draw_crops_figure(*crops); });

  auto trajectories = std::make_shared<TrajectoriesFigure>();
  cmd = figure->add_subcommand("trajectories", "One episode's paths from several runs, top-down");
  cmd->add_option("--runs", trajectories->runs, "run directories, comma-separated")
      ->required()
      ->delimiter(',');
  cmd->add_option("--episode", trajectories->episode, "episode id")->required();
  cmd->add_option("--labels", trajectories->labels,
                  "legend entries, comma-separated, one per run (default: the presets)")
      ->delimiter(',');
  cmd->add_option("--houses", trajectories->houses, "house plans (default: the first run's)");
  cmd->add_option("--out", trajectories->out, "output directory")->required();
  cmd->callback([trajectories] { draw_trajectories_figure(*trajectories); });

  auto frame = std::make_shared<FrameFigure>();
  cmd =
      figure->add_subcommand("frame", "A still of the trajectory-video frame at print resolution");
  cmd->add_option("--run", frame->run, "run directory")->required();
  cmd->add_option("--episode", frame->episode, "episode id")->required();
  cmd->add_option("--step", frame->step, "step; the episode's step count gives the final frame")
      ->required();
  cmd->add_option("--scale", frame->scale, "rasters at this multiple of the video's size")
      ->capture_default_str();
  cmd->add_option("--houses", frame->houses, "house plans (default: the run's)");
  cmd->add_option("--out", frame->out, "output directory")->required();
  cmd->callback([frame] { draw_frame_figure(*frame); });

  auto target = std::make_shared<TargetPointFigure>();
  cmd = figure->add_subcommand(
      "target-point", "Geodesic distance from the start, the shrunk target regions and P_GT");
  cmd->add_option("--house", target->house, "house plan, FILE.house.json")->required();
  cmd->add_option("--episode", target->episode, "episode id")->required();
  cmd->add_option("--episodes", target->episodes, "the episodes file that holds it");
  cmd->add_option("--run", target->run, "or a run directory that holds it");
  cmd->add_option("--out", target->out, "output directory")->required();
  cmd->callback([target] { draw_target_point_figure(*target); });

  auto curves = std::make_shared<TrainingCurvesFigure>();
  cmd = figure->add_subcommand(
      "training-curves", "Policy learning curves from training logs, against frames and time");
  cmd->add_option("--log", curves->logs,
                  "LABEL=MODEL.pt.log.jsonl, one curve; repeat for several (at most 8)")
      ->required()
      ->allow_extra_args(false);
  cmd->add_option("--out", curves->out, "BASE: writes BASE.pdf, BASE.svg and BASE.png")->required();
  cmd->add_option("--metric", curves->metric, "the logged metric drawn")
      ->capture_default_str()
      ->check(CLI::IsMember({"spl", "success", "reward"}));
  cmd->callback([curves] { draw_training_curves_figure(*curves); });
}

}  // namespace unscene
