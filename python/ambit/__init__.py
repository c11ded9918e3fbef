"""Ambit's Python side.

- `ambit.messages`: ctypes mirrors of every Rust message type (ambit-schemas), checked
  against Rust's layouts by tests/schemas_python_interop.rs. Needs only ctypes.
- `ambit.actor`: what a Python actor sees: `Ports`, `Publisher`, `Subscriber`,
  `Context` (needs iceoryx2 0.10).
- `ambit.runner`: the process the runtime starts for a `kind = "python"` actor
  (`python -m ambit.runner`); not called by hand.

A Python actor is a class in a file the manifest names:

    class Expert:
        def __init__(self, config: dict, ports: ambit.actor.Ports) -> None: ...
        def tick(self, ctx: ambit.actor.Context) -> None: ...
        # optional: start(ctx), stop(ctx), results() -> dict

docs/python-actors.md has the whole story.
"""

__all__ = ["messages"]
