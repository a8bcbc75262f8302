#!/usr/bin/env python3
"""Send glove samples to a glove-puppetry game over UDP (one JSON datagram per sample).

Use it as a template for any hand tracker (a camera hand-landmark model, a VR runtime's hand joints, another
glove): compute five finger bends in 0..1 (0 straight, 1 fully bent; thumb, index, middle, ring, pinky), and
optionally the wrist position in metres and its yaw/pitch/roll in degrees, and send one message per sample:

    {"glove": 0, "time": 1.25, "bends": [0.5, 0.2, 0.8, 0.8, 0.8],
     "position": [0.0, 0.0, 0.35], "orientation": [0.0, 0.0, 0.0], "buttons": 0}

Messages over 1024 bytes, or that are not valid, are counted and dropped by the receiver.
Without a tracker, this script sends finger walking (index and middle alternating) at --cadence Hz.

    python3 examples/udp_glove_sender.py --port 47610 --seconds 10
"""

import argparse
import json
import math
import socket
import time


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=47610)
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--rate", type=float, default=60.0, help="samples per second")
    p.add_argument("--cadence", type=float, default=1.5, help="gait cycles per second")
    p.add_argument("--glove", type=int, default=0)
    p.add_argument("--garbage", type=int, default=0, help="also send this many malformed datagrams")
    a = p.parse_args()

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    for _ in range(a.garbage):
        sock.sendto(b"{not json", (a.host, a.port))
    n = int(round(a.seconds * a.rate))
    start = time.monotonic()
    for i in range(n):
        t = i / a.rate
        swing = 0.3 * math.cos(2 * math.pi * a.cadence * t)
        msg = {
            "glove": a.glove,
            "time": t,
            "bends": [0.5, 0.45 - swing, 0.45 + swing, 0.8, 0.8],
            "position": [0.0, 0.0, 0.35],
            "orientation": [0.0, 0.0, 0.0],
            "buttons": 0,
        }
        sock.sendto(json.dumps(msg).encode(), (a.host, a.port))
        delay = start + (i + 1) / a.rate - time.monotonic()
        if delay > 0:
            time.sleep(delay)


if __name__ == "__main__":
    main()
