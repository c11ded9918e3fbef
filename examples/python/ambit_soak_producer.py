"""The soak's context producer: a Python WebSocket client at a steady rate.

`ambit soak` starts it beside the run (writing this file next to its manifest) and
stops it by closing its stdin; it can also run by hand against any context ingress:

    python3 ambit_soak_producer.py --url ws://127.0.0.1:9870/ --rate 1000 < /dev/tty

Every 10 ms (absolute pacing, no drift) it sends rate/100 messages: Kinect v2 frames,
1 in 10 a JSON-LD context document, 1 in 50 malformed JSON and 1 in 50 a frame with a
NaN coordinate (both of which the ingress must refuse). Message i (from 0) carries its
number where the bus keeps it: a frame's trackingId is 2**56 + i, a document's id
`urn:soak:i`, so a consumer can count every message exactly once.

It speaks the acknowledged protocol `ambit.ack/1` (docs/context-protocol.md; the client
is `ambit_ack_client.py`): a `hello` with its producer identity, each message as
`{"seq": i + 1, "msg": ...}`, every message kept until the ingress acknowledges it
(cumulatively, once it is on the bus) and resent after a reconnect. `--unacknowledged`
speaks the old form instead (bare frames, nothing resent), which loses what is in
flight when the ingress's process dies.

When stdin closes it stops sending new messages, waits up to --drain seconds for the
acknowledgement of everything it sent (0.3 s for the last refusals in the old form),
closes, and prints one JSON line on stdout: {"valid": n, "bad": n, "sending_s": s,
"refusals": n, "reconnects": n, "resent": n, "unacked_valid": n, "producer": id}
(`sending_s`: from its first batch to the stop, so (valid + bad) / sending_s is the
rate it kept). `refusals` counts
distinct refused messages; `unacked_valid` the valid ones never acknowledged.

Needs the `websockets` package (pip install websockets).
"""

import argparse
import json
import math
import os
import sys
import threading
import time

from ambit_ack_client import AckProducer, Gone

AMBIT_CONTEXT_IRI = "https://ambit.invalid/context/ambit.jsonld"
TRACKING_BASE = 1 << 56


def kinect_frame(i, nan=False):
    sway = 0.02 * math.sin(i * 0.3)
    joints = [{
        "cameraX": sway + 0.01 * j, "cameraY": 0.05 * j - 0.6, "cameraZ": 2.5,
        "orientationX": 0, "orientationY": 0, "orientationZ": 0, "orientationW": 1,
    } for j in range(25)]
    if nan:
        joints[0]["cameraX"] = float("nan")  # json writes NaN: not JSON, must be refused
    return json.dumps({"bodies": [
        {"trackingId": str(TRACKING_BASE + i), "tracked": True, "joints": joints}]})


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


def produce(client, rate, stop, drain_s):
    """Sends until `stop`, then drains; the counts and the seconds it sent for."""
    per_batch = max(rate / 100.0, 1.0)
    owed, i, tick = 0.0, 0, 0
    valid = bad = 0
    start = time.monotonic()
    while not stop.is_set():
        owed += per_batch
        while owed >= 1.0 and client.window_open():
            owed -= 1.0
            text, ok = message(i)
            i += 1
            client.send(text, valid=ok)
            if ok:
                valid += 1
            else:
                bad += 1
        client.poll()
        tick += 1
        delay = start + 0.01 * tick - time.monotonic()
        if delay > 0:
            time.sleep(delay)
    sending_s = time.monotonic() - start
    client.drain(drain_s)
    return valid, bad, sending_s


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", default="ws://127.0.0.1:9870/")
    ap.add_argument("--rate", type=float, default=1000.0, help="messages per second")
    ap.add_argument("--producer", default=f"soak-{os.getpid()}-{time.time_ns()}",
                    help="producer identity (keep it across restarts of this producer "
                         "only with its sequence numbers)")
    ap.add_argument("--drain", type=float, default=5.0,
                    help="seconds to wait for the last acknowledgements")
    ap.add_argument("--unacknowledged", action="store_true",
                    help="speak the old, unacknowledged form")
    args = ap.parse_args()
    if not (math.isfinite(args.rate) and args.rate > 0):
        ap.error(f"--rate must be a positive number of messages per second, got {args.rate}")
    stop = threading.Event()

    def wait_for_eof():
        sys.stdin.read()
        stop.set()

    threading.Thread(target=wait_for_eof, daemon=True).start()
    client = AckProducer(args.url, args.producer, acknowledged=not args.unacknowledged)
    try:
        valid, bad, sending_s = produce(client, args.rate, stop, args.drain)
    except Gone as e:
        print(f"the ingress is gone: {e}", file=sys.stderr)
        return 2
    finally:
        client.close()
    c = client.counts()
    print(json.dumps({"valid": valid, "bad": bad, "sending_s": sending_s, **c}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
