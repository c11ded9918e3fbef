"""The NAOqi bridge's guardian: a small process that rests the robot when the bridge's
process dies in a way that runs none of its own code (SIGKILL, a segfault, the OOM
killer), which `atexit` cannot cover.

    python -m ambit.naoqi_guardian --url tcp://<robot>:9559   (started by the bridge)

The bridge (`ambit.naoqi`) starts it in `start()` with a pipe on its stdin whose write
end only the bridge holds. The guardian opens its own `qi` session to the robot, says
`armed` on stdout, and blocks reading the pipe:

- a line `disarm` (the bridge's `stop()`, after it rested the robot itself): exit, no call;
- end of file without `disarm`: the kernel closed the bridge's end, so the bridge is
  gone: `ALMotion.rest()` on its session, or on a fresh one if that fails (retried with
  backoff for `--give-up-s`), then exit.

It runs in its own session (setsid) and ignores SIGINT and SIGHUP, so a Ctrl-C or a
closed terminal that ends the run does not end it before the bridge has stopped; it
outlives the bridge only as long as the rest takes.
"""

import argparse
import os
import signal
import subprocess
import sys
import threading
import time
from typing import Any, Optional

#: The bridge waits this long for `armed`, s (a robot that does not answer: the bridge
#: goes on, unguarded, and says so in its results).
ARM_TIMEOUT_S = 5.0


class Guardian:
    """The bridge's handle on its guardian process."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.proc = proc
        #: "armed", "unarmed" (no `armed` in time: the guardian could not reach the
        #: robot), "disarmed" (the bridge stopped cleanly), or "failed: <reason>".
        self.state = "unarmed"

    @staticmethod
    def spawn(url: str) -> "Guardian":
        """Starts `python -m ambit.naoqi_guardian --url url` and waits for `armed`."""
        proc = subprocess.Popen(
            [sys.executable, "-m", "ambit.naoqi_guardian", "--url", url],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=None,
            start_new_session=True, close_fds=True)
        g = Guardian(proc)
        armed = threading.Event()

        def read() -> None:  # libqi logs to stdout too: skip its lines
            for line in proc.stdout:
                if line.strip() == b"armed":
                    armed.set()
                    break

        reader = threading.Thread(target=read, daemon=True)
        reader.start()
        if armed.wait(ARM_TIMEOUT_S):
            g.state = "armed"
        elif proc.poll() is not None:
            g.state = f"failed: exited with {proc.returncode}"
        return g

    def disarm(self) -> None:
        """The bridge rested the robot itself: the guardian exits without a call."""
        try:
            self.proc.stdin.write(b"disarm\n")
            self.proc.stdin.close()
            self.proc.wait(5.0)
            self.state = "disarmed"
        except (OSError, subprocess.TimeoutExpired) as e:
            self.state = f"failed: {type(e).__name__}: {e}"


def connect(url: str) -> Any:
    import qi
    s = qi.Session()
    s.connect(url)
    return s, s.service("ALMotion")


def rest(url: str, motion: Optional[Any], give_up_s: float) -> bool:
    """ALMotion.rest() on `motion`, else on fresh sessions with backoff; True if done."""
    if motion is not None:
        try:
            motion.rest()
            return True
        except Exception as e:
            print(f"ambit.naoqi_guardian: rest on the armed session failed: {e}", file=sys.stderr)
    deadline, backoff = time.monotonic() + give_up_s, 0.05
    while True:
        try:
            _, m = connect(url)
            m.rest()
            return True
        except Exception as e:
            if time.monotonic() + backoff > deadline:
                print(f"ambit.naoqi_guardian: could not rest the robot at {url}: {e}", file=sys.stderr)
                return False
        time.sleep(backoff)
        backoff = min(2 * backoff, 0.5)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--url", required=True, help="the robot's endpoint, tcp://<robot>:9559")
    ap.add_argument("--give-up-s", type=float, default=10.0,
                    help="how long to retry the rest on fresh connections, s")
    a = ap.parse_args()
    for sig in (signal.SIGINT, signal.SIGHUP):
        signal.signal(sig, signal.SIG_IGN)
    session = motion = None
    try:
        session, motion = connect(a.url)
        os.write(1, b"armed\n")
    except Exception as e:  # unarmed: at EOF it still tries fresh connections
        print(f"ambit.naoqi_guardian: cannot reach {a.url}: {e}", file=sys.stderr)
    os.dup2(2, 1)  # the bridge reads up to `armed` only; libqi's log goes to stderr
    data = b""
    while True:
        chunk = os.read(0, 64)
        if not chunk:
            break
        data += chunk
        if b"disarm\n" in data:
            sys.exit(0)
    ok = rest(a.url, motion, a.give_up_s)
    del session
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
