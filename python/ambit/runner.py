"""The process of a `kind = "python"` actor: `python -m ambit.runner`, started and
supervised by Ambit's scheduler, never by hand.

It reads its start request (JSON) from the `AMBIT_ACTOR` environment variable, imports
the manifest's file, builds the class with `(config, ports)`, calls `start(ctx)` if the
class has one, reports READY, and then answers each `TickRelease` of its `release`
service with a `TickDone` on `done`: OK after `tick(ctx)` returned, ERROR with the
traceback when it raised, STOPPED with the JSON of `results()` after `stop(ctx)`. Event
services wake each side, so neither spins. It exits when asked to stop, or when its
parent (the scheduler's process) is gone.
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
import time
import traceback
from typing import Any, Dict

import iceoryx2 as iox2

from . import messages
from .actor import Context, Ports, open_service, service_name

#: How long the runner sleeps at most between checks that its parent still lives, s.
PARENT_POLL_S = 0.5
LINGER_S = 5.0
"""How long the process stays after a fatal answer for the scheduler to read it."""


def _load_class(path: str, name: str) -> type:
    spec = importlib.util.spec_from_file_location(f"ambit_actor_{abs(hash(path))}", path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot import {path}")
    module = importlib.util.module_from_spec(spec)
    sys.path.insert(0, os.path.dirname(path))  # the actor's own modules beside it
    spec.loader.exec_module(module)
    try:
        return getattr(module, name)
    except AttributeError:
        raise AttributeError(f"{path} defines no class `{name}`") from None


class Runner:
    """One actor's end of the tick protocol."""

    def __init__(self, request: Dict[str, Any]) -> None:
        self.request = request
        self.parent = os.getppid()
        iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
        self.node = (iox2.NodeBuilder.new()
                     .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
                     .create(iox2.ServiceType.Ipc))
        # A killed predecessor's ports would hold the topics' publisher slots.
        self.node.try_cleanup_dead_nodes()
        domain = request["domain"]
        control = request["control"]
        limits = control["limits"]
        self.release = (open_service(self.node, domain, control["release"], messages.TickRelease, limits)
                        .subscriber_builder().buffer_size(limits["buffer"]).create())
        self.done = (open_service(self.node, domain, control["done"], messages.TickDone, limits)
                     .publisher_builder().max_loaned_samples(2).create())
        self.wake = self._event(domain, control["release_event"], limits).listener_builder().create()
        self.woke = self._event(domain, control["done_event"], limits).notifier_builder().create()
        self.ctx = Context(request["name"], request["period_ns"], request["rng_seed"])
        self.ports = Ports(self.node, domain, request, self.ctx)
        self.seq = 0

    def _event(self, domain: str, topic: str, limits: Dict[str, Any]) -> Any:
        return (self.node.service_builder(iox2.ServiceName.new(service_name(domain, topic)))
                .event()
                .max_notifiers(limits["max_publishers"])
                .max_listeners(limits["max_subscribers"])
                .max_nodes(limits["max_nodes"])
                .open_or_create())

    def answer(self, tick: int, status: int, flags: int = 0, text: str = "") -> None:
        """Publishes a TickDone and wakes the scheduler."""
        sample = self.done.loan_uninit()
        d = sample.payload().contents
        d.header.seq = self.seq = self.seq + 1
        d.header.stamp_ns = self.ctx.now_ns
        d.header.frame = 0
        d.header.reserved = 0
        d.tick = tick
        d.status = status
        d.flags = flags
        d.reserved = 0
        d.len = 0
        if text:
            d.set_text(text)
        sample.assume_init().send()
        self.woke.notify()

    def linger(self) -> int:
        """After a fatal answer (a traceback): stays until the scheduler, having read it,
        ends this process, at most LINGER_S. Exiting at once could take the unread answer
        with its publisher. Returns the exit status, 1."""
        deadline = time.monotonic() + LINGER_S
        while time.monotonic() < deadline and os.getppid() == self.parent:
            self.wake.timed_wait(iox2.Duration.from_secs_f64(PARENT_POLL_S))
        return 1

    def next_release(self) -> Any:
        """The next TickRelease (a copy), waiting on the release event; None when the
        parent process is gone."""
        while True:
            s = self.release.receive()
            if s is not None:
                return messages.TickRelease.from_buffer_copy(s.payload().contents)
            if os.getppid() != self.parent:
                return None
            self.wake.timed_wait(iox2.Duration.from_secs_f64(PARENT_POLL_S))

    def run(self) -> int:
        """Builds the actor, answers releases until a stop; the exit status."""
        r = self.request
        try:
            cls = _load_class(r["path"], r["class"])
            actor = cls(r["config"], self.ports)
            if hasattr(actor, "start"):
                actor.start(self.ctx)
        except BaseException:
            self.answer(2**64 - 1, messages.TickDone.ERROR, text=traceback.format_exc())
            return self.linger()
        self.answer(2**64 - 1, messages.TickDone.READY)
        tick = getattr(actor, "tick")
        while True:
            rel = self.next_release()
            if rel is None:
                return 0
            ctx = self.ctx
            ctx.now_ns = rel.now_ns
            ctx.tick = rel.tick
            ctx._safe_mode = rel.safe_mode != 0
            ctx.flags = 0
            if rel.command == messages.TickRelease.STOP:
                try:
                    if hasattr(actor, "stop"):
                        actor.stop(ctx)
                    results = actor.results() if hasattr(actor, "results") else None
                    text = "" if results is None else json.dumps(results)
                except BaseException:
                    self.answer(rel.tick, messages.TickDone.ERROR, text=traceback.format_exc())
                    return self.linger()
                if len(text.encode("utf-8")) > messages.TICK_TEXT_CAPACITY:
                    self.answer(rel.tick, messages.TickDone.ERROR,
                                text=f"results() is {len(text)} bytes of JSON, more than the "
                                     f"{messages.TICK_TEXT_CAPACITY} a TickDone holds")
                    return self.linger()
                self.answer(rel.tick, messages.TickDone.STOPPED, text=text)
                return 0
            try:
                tick(ctx)
            except BaseException:
                self.answer(rel.tick, messages.TickDone.ERROR, text=traceback.format_exc())
                return self.linger()
            self.answer(rel.tick, messages.TickDone.OK, ctx.flags)


def main() -> int:
    """Entry point of `python -m ambit.runner`."""
    raw = os.environ.get("AMBIT_ACTOR")
    if raw is None:
        print("ambit.runner is started by Ambit's scheduler for a kind = \"python\" actor "
              "(it reads AMBIT_ACTOR); run the manifest with `ambit run` instead", file=sys.stderr)
        return 2
    return Runner(json.loads(raw)).run()


if __name__ == "__main__":
    sys.exit(main())
