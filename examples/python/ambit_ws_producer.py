"""A WebSocket producer for Ambit's context ingress (perception.context_ingress).

Sends Kinect v2 frames in the usual JSON shape (a standing person 2.5 m in front of
the camera, swaying slightly), optionally a JSON-LD context document and a set of bad
inputs, and prints every reply of the server as a JSON line on stdout.

    python3 ambit_ws_producer.py --url ws://127.0.0.1:9870/ --frames 30 --rate 30
    python3 ambit_ws_producer.py --url ws://127.0.0.1:9870/ --frames 5 --bad --context
    python3 ambit_ws_producer.py --token "$AMBIT_INGRESS_TOKEN" --frames 30

With --token, the token goes in an `Authorization: Bearer` header (the ingress's
`token` / `token_env` setting). A refused connection (no or wrong token) prints
{"closed": <code>, "reason": "..."} and exits with status 3.

Needs the `websockets` package (pip install websockets). The server answers only
refused messages, so the script waits --linger seconds for replies before closing.
"""

import argparse
import json
import math
import sys
import time

from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

JOINTS = 25
AMBIT_CONTEXT_IRI = "https://ambit.invalid/context/ambit.jsonld"

# Rough Kinect-frame heights (m above the floor) of the 25 joints of a 1.75 m person.
HEIGHTS = [0.96, 1.14, 1.54, 1.64, 1.45, 1.13, 0.88, 0.80, 1.45, 1.13, 0.88, 0.80, 0.93,
           0.50, 0.07, 0.03, 0.93, 0.50, 0.07, 0.03, 1.47, 0.73, 0.78, 0.73, 0.78]
LATERAL = [0, 0, 0, 0, -0.23, -0.26, -0.27, -0.27, 0.23, 0.26, 0.27, 0.27, -0.09, -0.09,
           -0.09, -0.09, 0.09, 0.09, 0.09, 0.09, 0, -0.27, -0.25, 0.27, 0.25]


def frame(i, camera_height=0.8):
    sway = 0.02 * math.sin(i * 0.3)
    joints = [{
        "cameraX": LATERAL[j] + sway, "cameraY": HEIGHTS[j] - camera_height, "cameraZ": 2.5,
        "orientationX": 0.0, "orientationY": 0.0, "orientationZ": 0.0, "orientationW": 1.0,
        "trackingState": 2,
    } for j in range(JOINTS)]
    return {"timestamp": time.time(), "bodies": [
        {"trackingId": "72057594037927936", "tracked": True, "joints": joints}]}


def bad_inputs():
    """(label, payload) pairs the server must refuse."""
    nan = json.dumps(frame(0)).replace('"cameraX": 0.0', '"cameraX": NaN', 1)
    short = frame(0)
    short["bodies"][0]["joints"] = short["bodies"][0]["joints"][:20]
    return [
        ("malformed", '{"bodies": ['),
        ("nan", nan),  # Python's json writes NaN, which is not JSON
        ("missing_joints", json.dumps(short)),
        ("binary", b"\x00\x01\x02"),
    ]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", default="ws://127.0.0.1:9870/")
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--rate", type=float, default=30.0, help="frames per second")
    ap.add_argument("--bad", action="store_true", help="also send bad inputs")
    ap.add_argument("--context", action="store_true", help="also send a JSON-LD document")
    ap.add_argument("--linger", type=float, default=0.5, help="seconds to wait for replies")
    ap.add_argument("--token", help="the ingress token (sent as Authorization: Bearer)")
    args = ap.parse_args()
    headers = {"Authorization": f"Bearer {args.token}"} if args.token else None
    try:
        return produce(args, headers)
    except ConnectionClosed as e:
        close = e.rcvd
        print(json.dumps({"closed": close.code if close else None,
                          "reason": close.reason if close else ""}), flush=True)
        return 3


def produce(args, headers):
    with connect(args.url, additional_headers=headers) as ws:
        for i in range(args.frames):
            ws.send(json.dumps(frame(i)))
            time.sleep(1.0 / args.rate)
        if args.context:
            ws.send(json.dumps({
                "@context": AMBIT_CONTEXT_IRI, "type": "Observation",
                "madeBySensor": "urn:ambit:python-producer", "observedProperty": "ambit:gesture",
                "hasSimpleResult": "beckon",
                "resultTime": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            }))
        if args.bad:
            for _, payload in bad_inputs():
                ws.send(payload)
        deadline = time.monotonic() + args.linger
        while time.monotonic() < deadline:
            try:
                reply = ws.recv(timeout=max(0.01, deadline - time.monotonic()))
            except TimeoutError:
                break
            print(reply, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
