"""The Python module: houses, episodes, the Env in Habitat's names, the built-in agents, the
Recorder's run directories, and that `unscene render` and `unscene view` read them."""

import collections.abc
import json
import os
import shutil
import subprocess
import threading
import unittest
import urllib.error
import urllib.request

import numpy as np

import unscene

TMP = os.path.join(os.environ.get("UNSCENE_TEST_TMP", "/tmp"), "python-module")
BINARY = os.environ.get("UNSCENE_BINARY", "unscene")


def read(*parts):
    with open(os.path.join(*parts)) as f:
        return f.read()


def read_json(*parts):
    return json.loads(read(*parts))


def setUpModule():
    global HOUSES, EPISODES
    shutil.rmtree(TMP, ignore_errors=True)
    os.makedirs(TMP)
    HOUSES = unscene.houses.generate("val", count=1, seed=7, out=os.path.join(TMP, "houses"))
    EPISODES = unscene.episodes.generate(HOUSES, count=3, seed=1)


def random_run(run_dir, episodes, max_steps=40, seed=0, **recorder_options):
    """A random agent (STOP only at the step limit's end), recorded; returns the summary."""
    rng = np.random.default_rng(seed)
    with unscene.Recorder(run_dir, HOUSES, agent="python-random", **recorder_options) as rec:
        for episode in episodes:
            env = unscene.Env(HOUSES[episode.scene_id], renderer="embree", resolution=64,
                              max_steps=max_steps)
            obs = env.reset(episode)
            rec.start_episode(env)
            while not env.episode_over:
                action = int(rng.integers(1, 4))
                obs = env.step(action)
                depth = (obs["depth"][:, :, 0] * 255).astype(np.uint8)
                rec.log_step(action, debug={"scalars": {"mean_depth": float(obs["depth"].mean()),
                                                        "signed": -1.0},
                                            "images": {"depth": depth}})
            rec.end_episode()
    return rec


class ObservationsTest(unittest.TestCase):
    def setUp(self):
        self.episode = EPISODES[0]
        self.env = unscene.Env(HOUSES[self.episode.scene_id], renderer="embree", resolution=64)
        self.obs = self.env.reset(self.episode)

    def test_habitat_names_shapes_and_types(self):
        obs = self.obs
        self.assertIsInstance(obs, collections.abc.Mapping)
        self.assertEqual(sorted(obs.keys()), sorted(
            ["rgb", "depth", "gps", "compass", "pointgoal_with_gps_compass", "roomgoal"]))
        self.assertEqual(obs["rgb"].shape, (64, 64, 3))
        self.assertEqual(obs["rgb"].dtype, np.uint8)
        self.assertEqual(obs["depth"].shape, (64, 64, 1))
        self.assertEqual(obs["depth"].dtype, np.float32)
        self.assertTrue(0 <= obs["depth"].min() and obs["depth"].max() <= 1)
        self.assertGreater(obs["rgb"].std(), 5)  # a picture, not a blank
        np.testing.assert_allclose(obs["gps"], [0, 0], atol=1e-6)
        np.testing.assert_allclose(obs["compass"], [0], atol=1e-6)
        self.assertEqual(unscene.ROOM_TYPES[int(obs["roomgoal"][0])], self.episode.target)

    def test_images_are_views_of_the_observation_not_copies(self):
        rgb = self.obs["rgb"]
        self.assertFalse(rgb.flags.owndata)
        self.assertIs(rgb.base, self.obs)
        again = self.obs["rgb"]
        self.assertEqual(rgb.__array_interface__["data"][0], again.__array_interface__["data"][0])

    def test_pointgoal_is_distance_and_angle_to_p_gt(self):
        rho, phi = self.obs["pointgoal_with_gps_compass"]
        goal, here = self.episode.goal_position, self.env.position
        self.assertAlmostEqual(rho, np.hypot(goal[0] - here[0], goal[2] - here[2]), places=4)
        # Turning towards the goal shrinks the angle; the sign says which way (left positive).
        turn = "TURN_LEFT" if phi > 0 else "TURN_RIGHT"
        if abs(phi) > np.radians(15):
            after = self.env.step(turn)
            self.assertLess(abs(after["pointgoal_with_gps_compass"][1]), abs(phi))

    def test_actions_by_name_case_id_and_dict(self):
        for action in ["move_forward", "TURN_LEFT", 3, {"action": "turn_left"}]:
            obs = self.env.step(action)
        self.assertEqual(obs.previous_action, "TURN_LEFT")
        self.assertEqual(obs.step, 4)
        with self.assertRaises(ValueError):
            self.env.step("JUMP")
        with self.assertRaises(ValueError):
            self.env.step(7)

    def test_stop_ends_the_episode_with_metrics(self):
        self.env.step("STOP")
        self.assertTrue(self.env.episode_over)
        m = self.env.get_metrics()
        self.assertEqual(m["success"], 0.0)  # the start is never in a room of the target type
        self.assertTrue(m["called_stop"])
        self.assertAlmostEqual(m["distance_to_goal"], self.env.distance_to_target(), places=6)
        with self.assertRaises(unscene.Error):
            self.env.step("MOVE_FORWARD")

    def test_ground_truth_crops(self):
        crops = self.env.ego_crops()
        self.assertEqual(crops.shape, (5, 64, 64))
        self.assertEqual(set(np.unique(crops)) - {0, 1, 2}, set())
        target = unscene.ROOM_TYPES.index(self.episode.target)
        self.assertGreater((crops[target] == 2).sum(), 0)  # the target room is in the house
        self.assertEqual(crops[target][32, 32], 1)  # and the agent is not in it


class AgentsTest(unittest.TestCase):
    def test_shortest_path_preset_reaches_the_room(self):
        episode = EPISODES[1]
        env = unscene.Env(HOUSES[episode.scene_id], renderer="none")
        agent = unscene.make_agent("shortest-path", env)
        obs = env.reset(episode)
        agent.reset(obs)
        while not env.episode_over:
            obs = env.step(agent.act(obs))
        self.assertEqual(env.get_metrics()["success"], 1.0)
        self.assertGreater(env.get_metrics()["spl"], 0.8)

    def test_a_preset_that_sees_needs_a_renderer(self):
        env = unscene.Env(HOUSES[EPISODES[0].scene_id], renderer="none")
        with self.assertRaises(unscene.Error):
            unscene.make_agent("gtmaps+pointpred+pointnav", env)
        with self.assertRaises(unscene.Error):
            unscene.make_agent("no-such-preset", env)

    def test_gt_maps_agent_debug_is_recorded_as_maps_and_points(self):
        episode = EPISODES[2]
        env = unscene.Env(HOUSES[episode.scene_id], renderer="embree", resolution=64,
                          max_steps=12)
        agent = unscene.make_agent("gtmaps+pointpred+pointnav", env)
        run = os.path.join(TMP, "gtmaps")
        with unscene.Recorder(run, HOUSES, agent="gtmaps+pointpred+pointnav") as rec:
            obs = env.reset(episode)
            agent.reset(obs)
            rec.start_episode(env)
            while not env.episode_over:
                action = agent.act(obs)
                debug = agent.debug()
                self.assertEqual(debug["beliefs"].shape, (5, 3, 64, 64))
                obs = env.step(action)
                rec.log_step(action, debug)
            metrics = rec.end_episode()
        self.assertAlmostEqual(metrics["map_miou"], 100.0, places=3)  # GT maps are the truth
        self.assertIn("point_error", metrics)
        steps = [json.loads(l)
                 for l in read(run, "episodes", episode.episode_id, "steps.jsonl").splitlines()]
        self.assertEqual(len(steps), 13)
        self.assertIsNotNone(steps[-1]["predicted_point"])
        self.assertTrue(os.path.isfile(os.path.join(run, "episodes", episode.episode_id,
                                                    "beliefs.bin")))


class RecorderTest(unittest.TestCase):
    def test_a_python_run_is_a_run_that_render_and_view_read(self):
        run = os.path.join(TMP, "random")
        rec = random_run(run, EPISODES[:2], config={"note": "test"})
        summary = rec.close()  # again: the same summary
        self.assertEqual(summary["episodes"], 2)
        self.assertEqual(summary["outcomes"]["timeout"], 2)
        run_json = read_json(run, "run.json")
        self.assertEqual(run_json["status"], "complete")
        self.assertEqual(run_json["config"]["agent"], "python-random")
        self.assertEqual(run_json["config"]["user"], {"note": "test"})
        lines = read(run, "metrics.jsonl").splitlines()
        self.assertEqual([json.loads(l)["episode_id"] for l in lines],
                         [e.episode_id for e in EPISODES[:2]])
        first = EPISODES[0].episode_id
        steps = [json.loads(l) for l in read(run, "episodes", first, "steps.jsonl").splitlines()]
        self.assertEqual(len(steps), 41)
        self.assertNotIn("scalars", steps[0])
        self.assertEqual(steps[1]["scalars"]["signed"], -1.0)

        # The CLI renders it, as any run.
        video_dir = os.path.join(TMP, "random-video")
        out = subprocess.run([BINARY, "render", run, "--episode", first, "--out", video_dir],
                             capture_output=True, text=True)
        self.assertEqual(out.returncode, 0, out.stderr)
        self.assertGreater(os.path.getsize(os.path.join(video_dir, "video.mp4")), 1000)
        # The module renders it too, frames included.
        frames = unscene.render(run, first, out=os.path.join(TMP, "random-frames"), frames=True)
        self.assertEqual(frames, 42)
        self.assertTrue(os.path.isfile(os.path.join(TMP, "random-frames", "frame_0041.png")))

        # And the viewer serves it, scalars and all.
        viewer = unscene.view(run)
        try:
            runs = json.loads(urllib.request.urlopen(viewer.url + "api/runs").read())
            self.assertEqual(len(runs), 1)
            episode = json.loads(
                urllib.request.urlopen(f"{viewer.url}api/runs/0/episodes/{first}").read())
            self.assertEqual(len(episode["steps"]), 41)
            self.assertIn("mean_depth", episode["steps"][5]["scalars"])
            frame = urllib.request.urlopen(f"{viewer.url}api/runs/0/episodes/{first}/frames/3.png")
            self.assertEqual(frame.read(8), b"\x89PNG\r\n\x1a\n")
            # The agent's own image panel, step by step.
            self.assertEqual(episode["panels"], ["depth"])
            panel = urllib.request.urlopen(
                f"{viewer.url}api/runs/0/episodes/{first}/panels/depth/0005.png").read()
            self.assertEqual(panel[:8], b"\x89PNG\r\n\x1a\n")
            with self.assertRaises(urllib.error.HTTPError):
                urllib.request.urlopen(f"{viewer.url}api/runs/0/episodes/{first}/panels/x..y/1.png")
        finally:
            viewer.stop()

    def test_a_run_directory_is_never_clobbered(self):
        run = os.path.join(TMP, "kept")
        random_run(run, EPISODES[:1], max_steps=5)
        with self.assertRaises(unscene.Error) as caught:
            unscene.Recorder(run, HOUSES)
        self.assertIn("overwrite=True", str(caught.exception))
        # With overwrite the old run stays whole until the new one is closed.
        rec = unscene.Recorder(run, HOUSES, agent="second", overwrite=True)
        self.assertEqual(read_json(run, "run.json")["config"]["agent"],
                         "python-random")
        rec.close()
        self.assertEqual(read_json(run, "run.json")["config"]["agent"],
                         "second")
        self.assertEqual(os.listdir(os.path.join(run, "episodes")), [])

    def test_misuse_is_a_clear_error(self):
        run = os.path.join(TMP, "misuse")
        rec = unscene.Recorder(run, HOUSES)
        env = unscene.Env(HOUSES[EPISODES[0].scene_id], renderer="none", max_steps=10)
        with self.assertRaises(unscene.Error):
            rec.log_step("MOVE_FORWARD")  # no episode open
        env.reset(EPISODES[0])
        rec.start_episode(env)
        env.step("TURN_LEFT")
        with self.assertRaises(unscene.Error) as caught:
            rec.log_step("MOVE_FORWARD")  # not the action the Env took
        self.assertIn("TURN_LEFT", str(caught.exception))
        rec.log_step("TURN_LEFT")
        with self.assertRaises(unscene.Error):
            rec.end_episode()  # not over
        with self.assertRaises(KeyError):
            env.step("TURN_LEFT")
            rec.log_step("TURN_LEFT", debug={"belief": None})  # a typo of beliefs
        with self.assertRaises(ValueError):
            env.step("TURN_LEFT")
            rec.log_step("TURN_LEFT", debug={"beliefs": np.zeros((5, 2, 8, 8))})
        with self.assertRaises(unscene.Error):
            env.step("TURN_LEFT")
            rec.log_step("TURN_LEFT", debug={"images": {"no/slash": np.zeros((4, 4), np.uint8)}})
        metrics = rec.end_episode(error="the policy diverged")
        self.assertEqual(metrics["outcome"], "agent_error")
        self.assertEqual(rec.close()["outcomes"]["agent_error"], 1)
        with self.assertRaises(RuntimeError):
            unscene.Recorder(os.path.join(TMP, "nohouses"), os.path.join(TMP, "absent"))

    def test_envs_step_in_parallel_threads(self):
        # env.step releases the GIL: two Envs in two threads give what each gives alone.
        def walk(episode, out):
            env = unscene.Env(HOUSES[episode.scene_id], renderer="embree", resolution=64)
            env.reset(episode)
            for i in range(30):
                obs = env.step("MOVE_FORWARD" if i % 5 else "TURN_RIGHT")
            out.append((episode.episode_id, obs["gps"].tolist(), float(obs["depth"].sum())))

        alone = []
        for e in EPISODES[:2]:
            walk(e, alone)
        together = []
        threads = [threading.Thread(target=walk, args=(e, together)) for e in EPISODES[:2]]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        self.assertEqual(sorted(alone), sorted(together))


class HousesAndEpisodesTest(unittest.TestCase):
    def test_episodes_round_trip_through_a_file(self):
        path = os.path.join(TMP, "episodes.json.gz")
        unscene.episodes.save(EPISODES, path)
        back = unscene.episodes.load(path)
        self.assertEqual([e.episode_id for e in back], [e.episode_id for e in EPISODES])
        np.testing.assert_allclose(back[0].goal_position, EPISODES[0].goal_position, atol=1e-4)
        # The CLI reads them as its own.
        out = subprocess.run([BINARY, "run", "--houses", HOUSES.dir, "--episodes", path,
                              "--agent", "random", "--out", os.path.join(TMP, "cli-run")],
                             capture_output=True, text=True)
        self.assertEqual(out.returncode, 0, out.stderr)

    def test_houses_and_bad_paths(self):
        self.assertEqual(len(HOUSES), 1)
        house_id = HOUSES.ids()[0]
        self.assertIn(house_id, HOUSES)
        house = unscene.houses.load_house(os.path.join(HOUSES.dir, house_id + ".house.json"))
        self.assertEqual(house.id, house_id)
        self.assertTrue(set(house.room_types) & set(unscene.ROOM_TYPES))
        with self.assertRaises(unscene.Error) as caught:
            unscene.episodes.load(os.path.join(TMP, "missing.json.gz"))
        self.assertIn("missing.json.gz", str(caught.exception))
        with self.assertRaises(unscene.Error):
            HOUSES["val-9999"]


if __name__ == "__main__":
    unittest.main()
