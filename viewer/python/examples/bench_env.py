"""Env stepping from Python against the same loop in C++ alone (docs/performance.md).
    PYTHONPATH=build/python /usr/bin/python3 viewer/python/examples/bench_env.py [STEPS]
Both loops step one Env of one house with the same actions and sensors; Python also reads
every observation's rgb and depth as numpy arrays (views, no copy). Prints steps per second
and the ratio, per renderer and resolution, in one run."""
import sys
import tempfile
import time

import unscene

steps = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
houses = unscene.houses.generate("val", count=1, seed=7, out=tempfile.mkdtemp())
episode = unscene.episodes.generate(houses, count=1, seed=1)[0]
house = houses[episode.scene_id]
print(f"{'renderer':<8} {'px':>4} {'C++ steps/s':>12} {'Python steps/s':>15} {'ratio':>6}")
for renderer, resolution in [("none", 0), ("embree", 64), ("embree", 128), ("gl", 128)]:
    native = unscene._native.native_steps_per_second(house, episode, renderer, resolution or 64,
                                                     steps)
    env = unscene.Env(house, renderer=renderer, resolution=resolution or 64,
                      max_steps=1 << 30)
    env.reset(episode)
    start = time.perf_counter()
    for i in range(steps):
        obs = env.step("TURN_LEFT" if i % 8 == 7 else "MOVE_FORWARD")
        if renderer != "none":
            rgb, depth = obs["rgb"], obs["depth"]
    python = steps / (time.perf_counter() - start)
    print(f"{renderer:<8} {resolution:>4} {native:>12.0f} {python:>15.0f} {python / native:>6.2f}")
