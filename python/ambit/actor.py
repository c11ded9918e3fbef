"""What a Python actor sees: its ports and, at each tick, its context.

A Python actor is a class named in the manifest (`kind = "python"`, `path`, `class`):

    class Follow:
        def __init__(self, config: dict, ports: Ports) -> None:
            self.odom = ports.subscribe("odom")      # declared in the manifest with a type
            self.cmd = ports.publish("cmd")
            self.gain = config["gain"]

        def tick(self, ctx: Context) -> None:
            o = self.odom.latest()
            with self.cmd.loan() as m:               # written in shared memory
                m.vx = self.gain * (0.0 if o is None else o.position.x)

Optional methods: `start(ctx)` (before the first tick), `stop(ctx)` (after the last),
`results() -> dict` (merged into the run report's `results`). Each port's message
class is the manifest's `type` (`ambit.messages`); the header's `seq` and `stamp_ns`
are stamped on publish as the Rust ports do.
"""

from __future__ import annotations

import contextlib
import ctypes
import random
from typing import Any, Dict, Iterator, List, Optional

import iceoryx2 as iox2

from . import messages


def service_name(domain: str, topic: str) -> str:
    """The iceoryx2 service of `topic` in the run `domain`: `ambit/<domain>/<topic>`."""
    return f"ambit/{domain}/{topic}"


def open_service(node: Any, domain: str, topic: str, payload: type, limits: Dict[str, Any]) -> Any:
    """Opens (or creates) a topic's publish-subscribe service with the manifest's limits,
    exactly as the Rust side's `ambit_runtime::bus::open_service` does."""
    return (
        node.service_builder(iox2.ServiceName.new(service_name(domain, topic)))
        .publish_subscribe(payload)
        .max_publishers(limits["max_publishers"])
        .max_subscribers(limits["max_subscribers"])
        .max_nodes(limits["max_nodes"])
        .subscriber_max_buffer_size(limits["buffer"])
        .history_size(limits["history"])
        .subscriber_max_borrowed_samples(2)
        .enable_safe_overflow(limits["overflow"] == "drop-oldest")
        .open_or_create()
    )


class Context:
    """The run as one tick sees it.

    Attributes:
        now_ns: the run's clock at this tick's release, ns (monotonic or simulated).
        tick: index of this tick, from 0.
        period_ns: the actor's period, ns.
        name: the actor's name in the manifest.
        rng: the actor's own `random.Random`, seeded from the run's seed and the actor's
            name as Rust actors' streams are (`seed ^ fnv1a64(name)`); Python's generator,
            so its numbers are not a Rust actor's.
    """

    def __init__(self, name: str, period_ns: int, rng_seed: int) -> None:
        self.name = name
        self.period_ns = period_ns
        self.now_ns = 0
        self.tick = 0
        self.rng = random.Random(rng_seed)
        self._safe_mode = False
        self.flags = 0

    @property
    def time(self) -> float:
        """The run's clock at this tick's release, s."""
        return self.now_ns * 1e-9

    @property
    def period_s(self) -> float:
        """The actor's period, s."""
        return self.period_ns * 1e-9

    def safe_mode(self) -> bool:
        """Whether the run is in safe mode (the walk stands still, the balancer holds)."""
        return self._safe_mode

    def enter_safe_mode(self) -> None:
        """Puts the run in safe mode after this tick."""
        self.flags |= messages.TickDone.FLAG_SAFE_MODE

    def request_stop(self) -> None:
        """Ends the run after this tick (e.g. a task whose episodes are done)."""
        self.flags |= messages.TickDone.FLAG_STOP_RUN


class Publisher:
    """A publisher port: `publish(msg)` copies a message, `loan()` writes one in place."""

    def __init__(self, port: str, topic: str, payload: type, inner: Any, ctx: Context) -> None:
        self.port = port
        self.topic = topic
        self.type = payload
        self._inner = inner
        self._ctx = ctx
        self._seq = 0
        self._size = ctypes.sizeof(payload)

    def _stamp(self, header: messages.Header) -> None:
        self._seq += 1
        header.seq = self._seq
        header.stamp_ns = self._ctx.now_ns

    def publish(self, msg: Any) -> None:
        """Sends a copy of `msg` (an instance of this port's message class), its header's
        `seq` (per port, from 1) and `stamp_ns` (this tick's time) stamped."""
        if not isinstance(msg, self.type):
            raise TypeError(f"port `{self.port}` publishes {self.type.__name__}, not {type(msg).__name__}")
        self._stamp(msg.header)
        self._inner.send_copy(msg)

    @contextlib.contextmanager
    def loan(self) -> Iterator[Any]:
        """A zeroed message in shared memory to fill in place; sent (stamped) when the
        `with` block ends without an exception, dropped otherwise."""
        sample = self._inner.loan_uninit()
        ctypes.memset(sample.payload_ptr, 0, self._size)
        msg = sample.payload().contents
        yield msg
        self._stamp(msg.header)
        sample.assume_init().send()


class Subscriber:
    """A subscriber port: `latest()` the newest sample, `drain()` every pending one."""

    def __init__(self, port: str, topic: str, payload: type, inner: Any) -> None:
        self.port = port
        self.topic = topic
        self.type = payload
        self._inner = inner

    def drain(self) -> List[Any]:
        """Every sample received since the last call, oldest first (copies)."""
        out = []
        while True:
            s = self._inner.receive()
            if s is None:
                return out
            out.append(self.type.from_buffer_copy(s.payload().contents))

    def latest(self) -> Optional[Any]:
        """The newest sample received since the last call (a copy), or None; older ones
        are dropped."""
        newest = None
        while True:
            s = self._inner.receive()
            if s is None:
                break
            newest = s
        return None if newest is None else self.type.from_buffer_copy(newest.payload().contents)


class Ports:
    """The ports the manifest declared for this actor, by port name."""

    def __init__(self, node: Any, domain: str, request: Dict[str, Any], ctx: Context) -> None:
        self._node = node
        self._domain = domain
        self._publish = request["publish"]
        self._subscribe = request["subscribe"]
        self._ctx = ctx

    def _spec(self, table: Dict[str, Any], port: str, word: str) -> Dict[str, Any]:
        if port not in table:
            have = ", ".join(sorted(table)) or "none"
            raise KeyError(f"no {word} port `{port}` in the manifest (its {word} ports: {have}); "
                           f"add it: {word} = {{ {port} = {{ topic = \"...\", type = \"...\" }} }}")
        return table[port]

    def publish(self, port: str) -> Publisher:
        """The publisher port `port` (its topic and type come from the manifest)."""
        spec = self._spec(self._publish, port, "publish")
        payload = messages.message_type(spec["type"])
        service = open_service(self._node, self._domain, spec["topic"], payload, spec["limits"])
        strategy = (iox2.BackpressureStrategy.DiscardData
                    if spec["limits"]["overflow"] == "drop-oldest"
                    else iox2.BackpressureStrategy.RetryUntilDelivered)
        inner = service.publisher_builder().backpressure_strategy(strategy).max_loaned_samples(2).create()
        return Publisher(port, spec["topic"], payload, inner, self._ctx)

    def subscribe(self, port: str) -> Subscriber:
        """The subscriber port `port` (its topic and type come from the manifest)."""
        spec = self._spec(self._subscribe, port, "subscribe")
        payload = messages.message_type(spec["type"])
        service = open_service(self._node, self._domain, spec["topic"], payload, spec["limits"])
        inner = service.subscriber_builder().buffer_size(spec["limits"]["buffer"]).create()
        return Subscriber(port, spec["topic"], payload, inner)
