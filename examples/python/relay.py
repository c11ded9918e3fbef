"""A Python actor that forwards every sample of `in` to `out` (same message type),
written in place into a loaned sample: relay2 of manifests/pipeline-demo-python.toml."""

import ctypes

from ambit.actor import Context, Ports


class Relay:
    """Forwards `in` to `out`; `results()` counts what it forwarded."""

    def __init__(self, config: dict, ports: Ports) -> None:
        self.inp = ports.subscribe("in")
        self.out = ports.publish("out")
        if self.inp.type is not self.out.type:
            raise TypeError(f"in is {self.inp.type.__name__} but out is {self.out.type.__name__}")
        self.size = ctypes.sizeof(self.out.type)
        self.forwarded = 0
        self.name = ""

    def start(self, ctx: Context) -> None:
        self.name = ctx.name

    def tick(self, ctx: Context) -> None:
        for m in self.inp.drain():
            with self.out.loan() as o:
                # The whole sample; the header is stamped anew on send.
                ctypes.memmove(ctypes.addressof(o), ctypes.addressof(m), self.size)
            self.forwarded += 1

    def results(self) -> dict:
        return {self.name: {"forwarded": self.forwarded}}
