"""Subscribe to an Ambit topic from Python and print each sample as a JSON line.

Reads the Rust payload straight from iceoryx2 shared memory through the ctypes mirrors
in python/ambit/messages.py (no copy, no serialisation on the wire).

    python3 ambit_subscribe.py --domain DOMAIN --topic human/skeleton --type Skeleton
    python3 ambit_subscribe.py --service ambit/DOMAIN/map/robot --type Pose --count 10

The service name is `ambit/<domain>/<topic>`. Samples go to stdout as JSON lines in the
same shape as the Rust serde form; progress goes to stderr. Exit status 0 when --count
samples arrived (or on Ctrl-C), 1 on --timeout.
"""

import argparse
import json
import os
import sys
import time

# The repository's Python package (python/ambit), also when it is not pip-installed.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))

import iceoryx2 as iox2  # noqa: E402

from ambit.messages import MESSAGES  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--domain", help="Ambit bus domain (the run's domain)")
    ap.add_argument("--topic", help="topic within the domain, e.g. human/skeleton")
    ap.add_argument("--service", help="full service name instead of --domain/--topic")
    ap.add_argument("--type", required=True, choices=sorted(MESSAGES), help="message type")
    ap.add_argument("--count", type=int, default=0, help="exit after N samples (0: never)")
    ap.add_argument("--timeout", type=float, default=0.0, help="give up after S seconds")
    args = ap.parse_args()
    if args.service is None:
        if not (args.domain and args.topic):
            ap.error("give --service, or both --domain and --topic")
        args.service = f"ambit/{args.domain}/{args.topic}"
    payload = MESSAGES[args.type]

    iox2.set_log_level_from_env_or(iox2.LogLevel.Warn)
    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
    service = (
        node.service_builder(iox2.ServiceName.new(args.service))
        .publish_subscribe(payload)
        .open_or_create()
    )
    subscriber = service.subscriber_builder().create()
    print(f"subscribed to {args.service} ({payload.type_name()})", file=sys.stderr, flush=True)

    received = 0
    deadline = time.monotonic() + args.timeout if args.timeout > 0 else None
    try:
        while args.count == 0 or received < args.count:
            if deadline is not None and time.monotonic() > deadline:
                print(f"timeout: {received} of {args.count} samples", file=sys.stderr)
                return 1
            node.wait(iox2.Duration.from_millis(2))
            while args.count == 0 or received < args.count:
                sample = subscriber.receive()
                if sample is None:
                    break
                # payload() is a ctypes pointer into shared memory; contents reads in place.
                print(json.dumps(sample.payload().contents.to_json()), flush=True)
                received += 1
    except (KeyboardInterrupt, iox2.NodeWaitFailure):
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
