"""The PyTorch example (viewer/python/examples/bc_policy.py) at a tiny size: it imitates the
expert better than always taking its most common action, and records and renders its run."""

import json
import os
import re
import shutil
import subprocess
import sys
import unittest

TMP = os.path.join(os.environ.get("UNSCENE_TEST_TMP", "/tmp"), "python-example")
EXAMPLE = os.path.join(os.environ.get("UNSCENE_EXAMPLES", "../../viewer/python/examples"),
                       "bc_policy.py")


def read(*parts):
    with open(os.path.join(*parts)) as f:
        return f.read()


class BehaviourCloningExampleTest(unittest.TestCase):
    def test_trains_runs_records_and_renders(self):
        shutil.rmtree(TMP, ignore_errors=True)
        run = os.path.join(TMP, "bc")
        out = subprocess.run([sys.executable, EXAMPLE, run, "8", "200"], capture_output=True,
                             text=True, timeout=600)
        self.assertEqual(out.returncode, 0, out.stderr)
        found = re.search(r"accuracy ([0-9.]+), most common action ([0-9.]+)", out.stdout)
        self.assertIsNotNone(found, out.stdout)
        accuracy, majority = float(found.group(1)), float(found.group(2))
        self.assertGreater(accuracy, majority + 0.05, out.stdout)
        self.assertEqual(json.loads(read(run, "run.json"))["status"], "complete")
        self.assertEqual(len(read(run, "metrics.jsonl").splitlines()), 4)
        videos = [d for d in os.listdir(os.path.join(run, "episodes"))
                  if os.path.isfile(os.path.join(run, "episodes", d, "video.mp4"))]
        self.assertEqual(len(videos), 1)


if __name__ == "__main__":
    unittest.main()
