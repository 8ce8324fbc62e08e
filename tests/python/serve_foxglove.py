"""A Foxglove WebSocket client watches `resodrive serve --foxglove` (tests/tests/suite/serve_foxglove.rs).

Usage: serve_foxglove.py WS_URL GCS_HOST:PORT DISTANCE_MM SERVO_TOPIC

Connects to WS_URL with the Foxglove protocol's subprotocol, reads the server's `serverInfo`
and `advertise`, subscribes to every channel, then, over the GCS port, switches axis 1's servo
on (no referencing needed: `RON 1 0`) and moves it by DISTANCE_MM at 5 mm/s. It collects the
binary message frames (opcode 1: subscription id, log time, payload) until SERVO_TOPIC (axis
1's) shows the commanded velocity back at zero after the move and a few messages more (or 60 s
pass), and prints one JSON line: the advertised channels, and per topic the messages received
with their log times. Exit status 3: the `websockets` package is missing.
"""

import json
import socket
import struct
import sys
import time

try:
    from websockets.sync.client import connect
except ImportError as e:  # the Rust test turns this into a failure, never a skip
    print(f"websockets is not installed: {e}", file=sys.stderr)
    sys.exit(3)

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01  # server → client binary opcode


def gcs(sock, line):
    """Sends a set command and returns the ERR? that follows it (as PIPython does)."""
    sock.sendall(line.encode() + b"\nERR?\n")
    answer = b""
    while not answer.endswith(b"\n"):
        chunk = sock.recv(64)
        if not chunk:
            raise RuntimeError(f"GCS connection closed after {line!r}")
        answer += chunk
    return int(answer)


def main():
    url, gcs_addr, distance_mm, x_topic = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
    host, port = gcs_addr.rsplit(":", 1)
    with connect(url, subprotocols=[SUBPROTOCOL], open_timeout=20, max_size=None) as ws:
        info = None
        channels = {}
        # serverInfo, then the advertisement of every channel (one or more messages).
        deadline = time.monotonic() + 20
        while info is None or not channels:
            msg = ws.recv(timeout=max(0.1, deadline - time.monotonic()))
            if isinstance(msg, str):
                op = json.loads(msg)
                if op["op"] == "serverInfo":
                    info = op
                elif op["op"] == "advertise":
                    for c in op["channels"]:
                        channels[c["id"]] = c
        subscriptions = {}
        for sub_id, (channel_id, c) in enumerate(sorted(channels.items()), start=1):
            subscriptions[sub_id] = c["topic"]
        ws.send(
            json.dumps(
                {
                    "op": "subscribe",
                    "subscriptions": [
                        {"id": sub_id, "channelId": channel_id}
                        for sub_id, (channel_id, _) in enumerate(sorted(channels.items()), start=1)
                    ],
                }
            )
        )
        received = {topic: [] for topic in subscriptions.values()}

        def take(timeout):
            msg = ws.recv(timeout=timeout)
            if isinstance(msg, bytes) and msg[0] == MESSAGE_DATA:
                sub_id, log_time = struct.unpack_from("<IQ", msg, 1)
                payload = json.loads(msg[13:])
                received[subscriptions[sub_id]].append({"log_time_ns": log_time, "message": payload})

        # Some messages at rest, then the move.
        while len(received[x_topic]) < 5:
            take(20)
        with socket.create_connection((host, int(port)), timeout=20) as sock:
            errors = [gcs(sock, "SVO 1 1"), gcs(sock, "RON 1 0"), gcs(sock, "VEL 1 5")]
            errors.append(gcs(sock, f"MVR 1 {distance_mm!r}"))
            moving = False
            after = 0
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and after < 5:
                seen = len(received[x_topic])
                take(max(0.1, deadline - time.monotonic()))
                if len(received[x_topic]) == seen:
                    continue
                v = received[x_topic][-1]["message"]["command_velocity_m_s"]
                moving = moving or v != 0.0
                if moving and v == 0.0:
                    after += 1
        print(
            json.dumps(
                {
                    "subprotocol": ws.subprotocol,
                    "server": info,
                    "channels": list(channels.values()),
                    "gcs_errors": errors,
                    "received": received,
                }
            )
        )


if __name__ == "__main__":
    main()
