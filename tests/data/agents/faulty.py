# An agent that goes wrong on purpose, for the tests of `--agent exec:` (docs/agents.md):
# `faulty.py crash|hang|garbage|bad-action N` behaves until step N of each episode, then
# exits, sleeps, prints a line that is not JSON, or names an action that does not exist.
import json
import sys
import time

mode, at = sys.argv[1], int(sys.argv[2])
inp = sys.stdin.buffer
for line in inp:
    msg = json.loads(line)
    inp.read(msg.get("rgb_bytes", 0) + msg.get("depth_bytes", 0))
    if msg["type"] != "act":
        continue
    if msg["step"] == at:
        if mode == "crash":
            sys.exit(3)
        if mode == "hang":
            time.sleep(3600)
        if mode == "garbage":
            print("hello, I am not JSON", flush=True)
            continue
        if mode == "bad-action":
            print(json.dumps({"action": "FLY"}), flush=True)
            continue
    print(json.dumps({"action": 1 if msg["step"] < 30 else "stop"}), flush=True)
