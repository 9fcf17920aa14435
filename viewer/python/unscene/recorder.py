"""unscene.Recorder: writes a run directory for an agent driven from Python."""

import json
import os
import sys

from . import _native


class Recorder:
    """Records episodes of unscene Envs into `run_dir`, an ordinary run directory (the files
    of `unscene run`, docs/formats.md), so `unscene render`, `unscene view`, compare and the
    figures read it.

        rec = unscene.Recorder("runs/mine", houses, agent="my-policy", config={"lr": 1e-3})
        obs = env.reset(episode); rec.start_episode(env)
        while not env.episode_over:
            action = policy(obs)
            obs = env.step(action)
            rec.log_step(action, debug={"predicted_point": p, "scalars": {"value": v}})
        rec.end_episode()
        rec.close()

    `houses` is the HouseSet (or directory) the episodes' houses come from. `debug` takes
    predicted_point and waypoint (2 numbers in the episode frame, as gps), plan (N x 2),
    beliefs (5 x 3 x N x N probabilities, as the built-in mappers' maps) and scalars (a dict
    of up to 32 numbers, plotted by the viewer); make_agent's agent.debug() gives the same
    dict. A run directory that holds anything is refused unless overwrite=True; the old run
    is replaced only once close() has written the new one.
    """

    def __init__(self, run_dir, houses, agent="python", nav="", episodes="", config=None,
                 overwrite=False):
        houses_dir = houses.dir if isinstance(houses, _native.HouseSet) else houses
        self._native = _native.RunRecorder(
            str(run_dir), str(houses_dir), agent=agent, nav=nav, episodes=str(episodes),
            renderer="none", resolution=0, config_json=json.dumps(config or {}),
            overwrite=overwrite, command=" ".join([os.path.basename(sys.executable)] + sys.argv))

    def start_episode(self, env):
        """Begins the episode `env` was just reset to."""
        self._native.start_episode(env)

    def log_step(self, action, debug=None):
        """Records the step env.step(action) just took, with the agent's debug dict."""
        self._native.log_step(action, debug)

    def end_episode(self, error=None):
        """Writes the episode (it must be over, or `error` says why the agent failed: the
        outcome is then agent_error). Returns its metrics dict."""
        return self._native.end_episode(error)

    def close(self):
        """Writes metrics.jsonl, summary.json and summary.md and marks the run complete;
        returns the summary dict. An episode still open and over is ended first."""
        return self._native.close()

    @property
    def run_dir(self):
        return self._native.out

    def __enter__(self):
        return self

    def __exit__(self, kind, value, traceback):
        if kind is None:
            self.close()
        # On an exception the run stays marked as not complete (run.json's status).
        return False
