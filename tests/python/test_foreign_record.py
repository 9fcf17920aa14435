"""A record written by another simulator's loop with plain Python (json and numpy, no unscene
import): an episode in a house unscene does not have, with its own top-down map and RGB
views (docs/formats.md, "Records of other simulators"). `unscene render` draws it and
`unscene view` serves it."""

import json
import math
import os
import re
import shutil
import struct
import subprocess
import unittest
import urllib.request
import zlib

import numpy as np

TMP = os.path.join(os.environ.get("UNSCENE_TEST_TMP", "/tmp"), "python-foreign")
BINARY = os.environ.get("UNSCENE_BINARY", "unscene")
BEDROOM, KITCHEN = 1, 3  # room types in docs/formats.md's order


def png(rgb):
    """A PNG of an H x W x 3 uint8 array, with zlib alone."""
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[y].tobytes() for y in range(h))
    chunk = lambda kind, data: (struct.pack(">I", len(data)) + kind + data +
                                struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def write_run(run):
    """Two rooms of 5 x 8 m side by side (a bedroom, then a kitchen), a doorway between them;
    the agent walks from the bedroom into the kitchen and stops."""
    episode_dir = os.path.join(run, "episodes", "0")
    os.makedirs(os.path.join(episode_dir, "rgb"))
    cell = 0.05
    topdown = np.full((180, 220), 255, np.uint8)  # outside
    topdown[10:170, 10:110] = BEDROOM
    topdown[10:170, 110:210] = KITCHEN
    topdown[10:170, 108:112] = 128 + KITCHEN  # the wall: in a room, not navigable
    topdown[80:100, 108:112] = KITCHEN  # its doorway
    np.save(os.path.join(episode_dir, "topdown.npy"), topdown)

    start, goal = [2.5, 0.0, 4.5], [6.0, 0.0, 4.5]
    steps, x = [], start[0]
    for t in range(16):
        if t > 0:
            x += 0.25
        steps.append({"t": t, "position": [x, 0.0, 4.5], "yaw": -math.pi / 2,
                      "action": None if t == 0 else ("STOP" if t == 15 else "MOVE_FORWARD"),
                      "collided": False, "geodesic_distance": max(0.0, 5.5 + 0.2 - x),
                      "room_type": "bedroom" if x < 5.5 else "kitchen",
                      "predicted_point": [6.2, 0.0, 4.4], "waypoint": None, "map_iou": None,
                      "scalars": {"value": 1.0 - t / 15}})
    x_end = steps[-1]["position"][0]
    metrics = {"episode_id": "0", "scene_id": "habitat/apartment_1", "target_room_type": "kitchen",
               "success": True, "spl": 0.9, "path_length": x_end - start[0],
               "geodesic_distance": 3.5, "final_distance": 0.0, "steps": 15, "collisions": 0,
               "called_stop": True, "stopped_in": "kitchen", "outcome": "success",
               "point_error": 0.22, "map_miou": None, "map_confusion": None}
    yaw = -math.pi / 2  # facing +x
    episode = {"episode_id": "0", "scene_id": "habitat/apartment_1", "start_position": start,
               "start_rotation": [0.0, math.sin(yaw / 2), 0.0, math.cos(yaw / 2)],
               "goals": [{"position": goal, "radius": 0.2, "room_id": 1, "room_name": "kitchen"}],
               "info": {"geodesic_distance": 3.5, "target_room_type": "kitchen",
                        "target_room_index": KITCHEN, "aim_position": [6.3, 0.0, 4.5]}}
    with open(os.path.join(episode_dir, "episode.json"), "w") as f:
        json.dump({"format": "unscene.episode", "version": 1, "renderer": "gl", "metrics": metrics,
                   "episodes": [episode],
                   "topdown": {"file": "topdown.npy", "origin": [0.0, 0.0],
                               "metres_per_cell": cell}}, f)
    with open(os.path.join(episode_dir, "steps.jsonl"), "w") as f:
        f.writelines(json.dumps(s) + "\n" for s in steps)
    with open(os.path.join(episode_dir, "metrics.json"), "w") as f:
        f.write(json.dumps(metrics) + "\n")
    for t in range(len(steps)):  # a view that brightens as the agent walks
        view = np.zeros((96, 96, 3), np.uint8)
        view[:, :, 0] = 40 + 10 * t
        view[48:, :, 1] = 200
        with open(os.path.join(episode_dir, "rgb", f"{t:04d}.png"), "wb") as f:
            f.write(png(view))
    with open(os.path.join(run, "metrics.jsonl"), "w") as f:
        f.write(json.dumps(metrics) + "\n")
    with open(os.path.join(run, "run.json"), "w") as f:
        json.dump({"format": "unscene.run", "version": 1, "status": "complete",
                   "config": {"agent": "habitat-ppo"}}, f)


class ForeignRecordTest(unittest.TestCase):
    def test_a_record_of_another_simulator_renders_and_is_served(self):
        shutil.rmtree(TMP, ignore_errors=True)
        run = os.path.join(TMP, "habitat-run")
        write_run(run)
        out = os.path.join(TMP, "video")
        done = subprocess.run([BINARY, "render", run, "--episode", "0", "--out", out, "--frames"],
                              capture_output=True, text=True)
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertIn("wrote 17 frames", done.stdout)
        self.assertGreater(os.path.getsize(os.path.join(out, "video.mp4")), 1000)

        viewer = subprocess.Popen([BINARY, "view", run, "--port", "0"], stdout=subprocess.PIPE,
                                  text=True)
        try:
            url = re.search(r"http://\S+", viewer.stdout.readline()).group(0)
            episode = json.loads(urllib.request.urlopen(url + "api/runs/0/episodes/0").read())
            self.assertEqual(episode["scene_id"], "habitat/apartment_1")
            self.assertEqual(len(episode["steps"]), 16)
            frame = urllib.request.urlopen(url + "api/runs/0/episodes/0/frames/5.png").read()
            self.assertEqual(frame[:8], b"\x89PNG\r\n\x1a\n")
        finally:
            viewer.terminate()
            viewer.wait(10)
            viewer.stdout.close()

    def test_a_bad_map_is_an_error_naming_the_file(self):
        run = os.path.join(TMP, "bad-run")
        shutil.rmtree(run, ignore_errors=True)
        write_run(run)
        np.save(os.path.join(run, "episodes", "0", "topdown.npy"), np.zeros((4, 4), np.float32))
        done = subprocess.run([BINARY, "render", run, "--episode", "0", "--out",
                               os.path.join(TMP, "bad-video")], capture_output=True, text=True)
        self.assertNotEqual(done.returncode, 0)
        self.assertIn("topdown.npy: the map must be uint8", done.stderr)
        self.assertEqual(len(done.stderr.strip().splitlines()), 1, done.stderr)


if __name__ == "__main__":
    unittest.main()
