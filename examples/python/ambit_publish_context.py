"""Publish JSON-LD context documents onto an Ambit topic as `ambit::ContextEvent`.

    python3 ambit_publish_context.py --domain DOMAIN --topic context/events \
        --document '{"@context": "...", "@type": "sosa:Observation", ...}' --count 10 --rate 100

Each sample gets seq 1, 2, ... and a CLOCK_MONOTONIC stamp in ns. Exit status 0 after
--count samples.
"""

import argparse
import os
import sys
import time

# The repository's Python package (python/ambit), also when it is not pip-installed.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))

import iceoryx2 as iox2  # noqa: E402

from ambit.messages import FRAME_NONE, ContextEvent  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--domain")
    ap.add_argument("--topic")
    ap.add_argument("--service", help="full service name instead of --domain/--topic")
    ap.add_argument("--document", help="the JSON-LD text (default: read --file)")
    ap.add_argument("--file", help="file holding the JSON-LD text")
    ap.add_argument("--count", type=int, default=1)
    ap.add_argument("--rate", type=float, default=100.0, help="samples per second")
    args = ap.parse_args()
    if args.service is None:
        if not (args.domain and args.topic):
            ap.error("give --service, or both --domain and --topic")
        args.service = f"ambit/{args.domain}/{args.topic}"
    if args.document is None:
        if args.file is None:
            ap.error("give --document or --file")
        with open(args.file, encoding="utf-8") as f:
            args.document = f.read()

    iox2.set_log_level_from_env_or(iox2.LogLevel.Warn)
    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
    service = (
        node.service_builder(iox2.ServiceName.new(args.service))
        .publish_subscribe(ContextEvent)
        .open_or_create()
    )
    publisher = service.publisher_builder().create()
    print(f"publishing to {args.service}", file=sys.stderr, flush=True)

    msg = ContextEvent()
    msg.set_document(args.document)
    msg.header.frame = FRAME_NONE
    period = 1.0 / args.rate
    for seq in range(1, args.count + 1):
        msg.header.seq = seq
        msg.header.stamp_ns = time.monotonic_ns()
        publisher.send_copy(msg)
        time.sleep(period)
    return 0


if __name__ == "__main__":
    sys.exit(main())
