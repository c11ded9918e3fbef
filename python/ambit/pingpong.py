"""The baseline of `ambit bench python`: a bare iceoryx2 echo loop, no Ambit layer.

    python -m ambit.pingpong --domain DOMAIN --count N

It answers each `TickRelease` on `ambit/<domain>/bench/ping` with a `TickDone` (header
and tick written in a loan, as the actor runner does) on `ambit/<domain>/bench/pong`,
with the same event wake-ups (`bench/ping-event`, `bench/pong-event`) and service limits
as a Python actor's tick protocol: what the protocol costs without `ambit.runner`,
`ambit.actor` and the scheduler around it. Prints `ready` when connected.
"""

from __future__ import annotations

import argparse
import sys

import iceoryx2 as iox2

from . import messages
from .actor import service_name

#: The control services' limits (ambit_runtime::python::CONTROL_LIMITS).
LIMITS = dict(buffer=4, history=0, max_publishers=2, max_subscribers=2, max_nodes=4)


def _pubsub(node, domain: str, topic: str, payload: type):
    return (node.service_builder(iox2.ServiceName.new(service_name(domain, topic)))
            .publish_subscribe(payload)
            .max_publishers(LIMITS["max_publishers"])
            .max_subscribers(LIMITS["max_subscribers"])
            .max_nodes(LIMITS["max_nodes"])
            .subscriber_max_buffer_size(LIMITS["buffer"])
            .history_size(LIMITS["history"])
            .subscriber_max_borrowed_samples(2)
            .enable_safe_overflow(True)
            .open_or_create())


def _event(node, domain: str, topic: str):
    return (node.service_builder(iox2.ServiceName.new(service_name(domain, topic)))
            .event()
            .max_notifiers(LIMITS["max_publishers"])
            .max_listeners(LIMITS["max_subscribers"])
            .max_nodes(LIMITS["max_nodes"])
            .open_or_create())


def main() -> int:
    """Echoes --count pings, then exits."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--domain", required=True)
    ap.add_argument("--count", type=int, required=True)
    args = ap.parse_args()
    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
    ping = _pubsub(node, args.domain, "bench/ping", messages.TickRelease).subscriber_builder() \
        .buffer_size(LIMITS["buffer"]).create()
    pong = _pubsub(node, args.domain, "bench/pong", messages.TickDone).publisher_builder() \
        .max_loaned_samples(2).create()
    wake = _event(node, args.domain, "bench/ping-event").listener_builder().create()
    woke = _event(node, args.domain, "bench/pong-event").notifier_builder().create()
    print("ready", flush=True)
    timeout = iox2.Duration.from_secs(5)
    done = 0
    while done < args.count:
        s = ping.receive()
        if s is None:
            if not wake.timed_wait(timeout):
                print(f"no ping for 5 s after {done}", file=sys.stderr)
                return 1
            continue
        tick = s.payload().contents.tick
        out = pong.loan_uninit()
        d = out.payload().contents
        d.tick = tick
        d.status = messages.TickDone.OK
        d.flags = 0
        d.len = 0
        out.assume_init().send()
        woke.notify()
        done += 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
