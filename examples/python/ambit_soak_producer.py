"""The soak's context producer: a Python WebSocket client at a steady rate.

`ambit soak` starts it beside the run (writing this file next to its manifest) and
stops it by closing its stdin; it can also run by hand against any context ingress:

    python3 ambit_soak_producer.py --url ws://127.0.0.1:9870/ --rate 1000 < /dev/tty

Every 10 ms (absolute pacing, no drift) it sends rate/100 messages: Kinect v2 frames,
1 in 10 a JSON-LD context document, 1 in 50 malformed JSON and 1 in 50 a frame with a
NaN coordinate (both of which the ingress must refuse). Between batches it reads the
server's replies (the ingress answers only refusals). When stdin closes it lingers
0.3 s for the last replies, closes, and prints one JSON line on stdout:
{"valid": n, "bad": n, "refusals": n, "reconnects": n}. A connection error counts a
reconnect and connects again (the ingress may not be up yet).

Needs the `websockets` package (pip install websockets).
"""

import argparse
import json
import math
import sys
import threading
import time

from websockets.exceptions import ConnectionClosed, InvalidHandshake
from websockets.sync.client import connect

AMBIT_CONTEXT_IRI = "https://ambit.invalid/context/ambit.jsonld"


def kinect_frame(i, nan=False):
    sway = 0.02 * math.sin(i * 0.3)
    joints = [{
        "cameraX": sway + 0.01 * j, "cameraY": 0.05 * j - 0.6, "cameraZ": 2.5,
        "orientationX": 0, "orientationY": 0, "orientationZ": 0, "orientationW": 1,
    } for j in range(25)]
    if nan:
        joints[0]["cameraX"] = float("nan")  # json writes NaN: not JSON, must be refused
    return json.dumps({"bodies": [
        {"trackingId": "72057594037927936", "tracked": True, "joints": joints}]})


def context_doc(i):
    return json.dumps({
        "@context": AMBIT_CONTEXT_IRI, "id": f"urn:soak:{i}", "type": "Observation",
        "madeBySensor": "urn:ambit:python-soak-producer", "observedProperty": "ambit:gesture",
        "hasSimpleResult": "beckon", "resultTime": "2026-12-14T11:30:00.25Z",
    })


def message(i):
    """Message i of the stream and whether it is valid."""
    k = i % 50
    if k == 7:
        return '{"bodies": [{"trackingId": "1", "joints": [', False
    if k == 31:
        return kinect_frame(i, nan=True), False
    if k % 10 == 3:
        return context_doc(i), True
    return kinect_frame(i), True


class Counts:
    def __init__(self):
        self.valid = self.bad = self.refusals = self.reconnects = 0

    def json(self):
        return json.dumps({"valid": self.valid, "bad": self.bad,
                           "refusals": self.refusals, "reconnects": self.reconnects})


def drain(ws, counts, seconds=0.0):
    """Reads replies for up to `seconds` (0: only those already here)."""
    deadline = time.monotonic() + seconds
    while True:
        try:
            reply = ws.recv(timeout=max(0.0, deadline - time.monotonic()))
        except TimeoutError:
            return
        if isinstance(reply, str):
            counts.refusals += 1


def produce(url, rate, stop, counts):
    per_batch = max(rate / 100.0, 1.0)
    owed, i, tick = 0.0, 0, 0
    start = time.monotonic()
    while not stop.is_set():
        try:
            ws = connect(url, open_timeout=1.0)
        except (OSError, InvalidHandshake, TimeoutError):
            time.sleep(0.05)  # the ingress is not up yet
            continue
        try:
            with ws:
                while not stop.is_set():
                    owed += per_batch
                    while owed >= 1.0:
                        owed -= 1.0
                        text, valid = message(i)
                        i += 1
                        ws.send(text)
                        if valid:
                            counts.valid += 1
                        else:
                            counts.bad += 1
                    drain(ws, counts)
                    tick += 1
                    delay = start + 0.01 * tick - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)
                drain(ws, counts, 0.3)
        except (ConnectionClosed, OSError):
            if not stop.is_set():
                counts.reconnects += 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", default="ws://127.0.0.1:9870/")
    ap.add_argument("--rate", type=float, default=1000.0, help="messages per second")
    args = ap.parse_args()
    if not (math.isfinite(args.rate) and args.rate > 0):
        ap.error(f"--rate must be a positive number of messages per second, got {args.rate}")
    stop, counts = threading.Event(), Counts()

    def wait_for_eof():
        sys.stdin.read()
        stop.set()

    threading.Thread(target=wait_for_eof, daemon=True).start()
    produce(args.url, args.rate, stop, counts)
    print(counts.json(), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
