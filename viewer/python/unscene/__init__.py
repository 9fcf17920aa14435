"""unscene from Python: RoomNav episodes in unscene's houses, stepped with Habitat's names,
recorded as ordinary run directories that `unscene render` and `unscene view` read.

    import unscene
    houses = unscene.houses.generate("val", count=2, seed=7)
    episodes = unscene.episodes.generate(houses, count=4, seed=1)
    env = unscene.Env(houses[episodes[0].scene_id], renderer="embree", resolution=128)
    with unscene.Recorder("runs/mine", houses, agent="my-agent") as rec:
        obs = env.reset(episodes[0])
        rec.start_episode(env)
        while not env.episode_over:
            obs = env.step("MOVE_FORWARD")
            rec.log_step("MOVE_FORWARD", debug={"scalars": {"speed": 1.0}})
        rec.end_episode()

docs/python.md describes every name.
"""

import collections.abc as _abc

from . import _native
from ._native import (
    ACTIONS,
    ROOM_TYPES,
    Agent,
    Env,
    Episode,
    Error,
    House,
    HouseSet,
    Observations,
    presets,
)
from . import episodes, houses
from .recorder import Recorder

_abc.Mapping.register(Observations)

__all__ = [
    "ACTIONS", "ROOM_TYPES", "Agent", "Env", "Episode", "Error", "House", "HouseSet",
    "Observations", "Recorder", "episodes", "houses", "make_agent", "presets", "render", "view",
]


def make_agent(preset, env, nav="planner", seed=0, models_dir=None):
    """A built-in preset (unscene.presets()) as an agent on `env`: agent.reset(obs) with
    each episode's first observations, agent.act(obs) -> action name, agent.debug() -> the
    dict Recorder.log_step takes. Oracle presets read the Env's ground truth."""
    return Agent(preset, env, nav=nav, seed=seed, models_dir=models_dir or "")


def render(run, episode, out=None, scale=1, fps=10, frames=False):
    """Draws one episode of a run directory into `out` (default: the episode's directory):
    video.mp4 and, with frames=True, frame_NNNN.png. Returns the number of frames."""
    return _native.render(str(run), str(episode), str(out) if out else "", scale=scale,
                          fps=fps, frames=frames)


def view(runs, port=0, host="127.0.0.1", block=False):
    """Serves the web viewer for one run directory or a list of them. Returns a Viewer
    (.url, .port, .stop()) serving on a thread of its own; block=True serves until Ctrl-C."""
    if isinstance(runs, (str, bytes)) or hasattr(runs, "__fspath__"):
        runs = [runs]
    viewer = _native.Viewer([str(r) for r in runs], host=host, port=port)
    if not block:
        return viewer
    print(f"unscene view: {viewer.url}  (Ctrl-C to stop)", flush=True)
    try:
        import threading
        threading.Event().wait()
    except KeyboardInterrupt:
        pass
    finally:
        viewer.stop()
    return viewer
