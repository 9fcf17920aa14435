# A RoomNav agent for `unscene run --agent exec:"/usr/bin/python3 walker.py"` (docs/agents.md):
# it walks forward, turns away from near obstacles in its depth image, and stops after 40
# steps. It reads the protocol with the standard library alone (numpy is optional).
import json
import struct
import sys

inp, out = sys.stdin.buffer, sys.stdout
for line in inp:
    msg = json.loads(line)
    payload = inp.read(msg.get("rgb_bytes", 0) + msg.get("depth_bytes", 0))
    if msg["type"] != "act":
        continue  # "reset": a new episode begins; no reply
    depth = payload[msg["rgb_bytes"]:]
    w, h = msg["width"], msg["height"]
    # Depth is float32, metres / 10; the centre pixel of the middle row.
    centre = struct.unpack_from("<f", depth, 4 * (h // 2 * w + w // 2))[0] if w else 1.0
    if msg["step"] >= 40:
        action = "STOP"
    elif centre < 0.05:
        action = "TURN_LEFT"
    else:
        action = "MOVE_FORWARD"
    gps = msg["gps"]
    reply = {"action": action, "predicted_point": [gps[0] + 2.0, gps[1]]}
    out.write(json.dumps(reply) + "\n")
    out.flush()
