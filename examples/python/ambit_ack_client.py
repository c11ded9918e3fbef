"""A producer client of Ambit's context ingress speaking the acknowledged protocol.

`ambit.ack/1` (docs/context-protocol.md) is at least once on the wire and exactly once
on the bus, as MQTT's QoS 1 with de-duplication: the client says
`{"hello": "ambit.ack/1", "producer": "<id>"}` and hears `{"welcome": ..., "acked": n}`
(the last of its sequence numbers the ingress has handled); it sends each message as
`{"seq": n, "msg": <Kinect frame or JSON-LD document>}` and keeps it until an
`{"ack": m}` with m >= n says it is on the bus (or refused: a refusal `{"error": ...,
"seq": n}` names it, before the acknowledgement); after a reconnect it resends what was
not acknowledged, and the ingress drops what it already has by sequence number (and
refuses a bad one again).

    client = AckProducer("ws://127.0.0.1:9870/", "kinect-lab-1")
    client.send(json.dumps(frame))   # kept until acknowledged
    client.poll()                    # reads acknowledgements and refusals, reconnects
    client.drain(5.0)                # waits for the last acknowledgements
    client.close()

The identity must be unique per producer and kept with its sequence numbers: a new
producer process takes a new identity (the default of `ambit_soak_producer.py` is its
pid and start time). `acknowledged=False` speaks the old form (bare frames, no
acknowledgements, nothing resent) for comparison.

Needs the `websockets` package (pip install websockets).
"""

import collections
import json
import time

from websockets.exceptions import ConnectionClosed, InvalidURI, WebSocketException
from websockets.sync.client import connect

PROTOCOL = "ambit.ack/1"


class Gone(Exception):
    """The ingress refused the hello for good (a protocol or identity error)."""


class AckProducer:
    """One producer identity's connection, unacknowledged messages and counts."""

    def __init__(self, url, producer, acknowledged=True, window=8192, headers=None,
                 retry_s=0.05):
        self.url, self.producer, self.acknowledged = url, producer, acknowledged
        self.window, self.headers, self.retry_s = window, headers, retry_s
        self.ws = None
        self.seq = 0
        self.acked = 0
        self.pending = collections.deque()  # (seq, text, valid), oldest first
        self.refused = set()
        self.refusals_unacknowledged = 0
        self.reconnects = self.resent = 0
        self.connected_once = False
        self.last_attempt = 0.0

    # -- connection -------------------------------------------------------------------
    def _lost(self):
        if self.ws is not None:
            try:
                self.ws.close()
            except Exception:  # noqa: BLE001 - the socket is broken already
                pass
        self.ws = None
        self.reconnects += 1

    def _connect(self):
        """One attempt (at most every retry_s); True when connected and resent."""
        if self.ws is not None:
            return True
        now = time.monotonic()
        if now - self.last_attempt < self.retry_s:
            return False
        self.last_attempt = now
        try:
            ws = connect(self.url, open_timeout=1.0, additional_headers=self.headers)
        except InvalidURI as e:
            raise Gone(str(e)) from e
        except (OSError, WebSocketException, TimeoutError):
            return False  # not up yet, or closed during the handshake (a dying ingress)
        try:
            if self.acknowledged:
                ws.send(json.dumps({"hello": PROTOCOL, "producer": self.producer}))
                welcome = json.loads(ws.recv(timeout=2.0))
                if "welcome" not in welcome:
                    ws.close()
                    if "connected already" in welcome.get("detail", ""):
                        return False  # the ingress has not seen our last close yet
                    raise Gone(f"hello refused: {welcome}")
                # Everything not acknowledged on a connection is resent, the part that
                # `acked` covers too: the ingress drops those that are valid and refuses
                # the bad ones again, so a refusal that died with a killed ingress (its
                # socket reset with our frames unread) is heard all the same.
                self.acked = max(self.acked, int(welcome["acked"]))
                self.ws = ws
                for seq, text, _ in list(self.pending):
                    ws.send(self._frame(seq, text))
                    self.resent += 1 if self.connected_once else 0
            else:
                self.ws = ws
        except (OSError, WebSocketException, TimeoutError, ValueError):
            self.ws = None
            return False
        self.connected_once = True
        return True

    @staticmethod
    def _frame(seq, text):
        return f'{{"seq":{seq},"msg":{text}}}'

    def _acknowledge(self, ack):
        self.acked = max(self.acked, ack)
        while self.pending and self.pending[0][0] <= self.acked:
            self.pending.popleft()

    # -- sending ----------------------------------------------------------------------
    def window_open(self):
        """Whether another message fits the unacknowledged window."""
        return len(self.pending) < self.window

    def send(self, text, valid=True):
        """Sends one message (a JSON text); kept until acknowledged. Its number."""
        self.seq += 1
        if not self.acknowledged:
            while not self._connect():
                time.sleep(self.retry_s)
            try:
                self.ws.send(text)
            except (ConnectionClosed, OSError):
                self._lost()  # the old form: this message is gone
            return self.seq
        self.pending.append((self.seq, text, valid))
        if self.ws is None:
            self._connect()  # resends everything pending, this one included
            return self.seq
        try:
            self.ws.send(self._frame(self.seq, text))
        except (ConnectionClosed, OSError):
            self._lost()
        return self.seq

    def poll(self, timeout=0.0):
        """Reads the replies already here (or for up to `timeout` s); reconnects."""
        if self.ws is None and not self._connect():
            return
        deadline = time.monotonic() + timeout
        while True:
            try:
                reply = self.ws.recv(timeout=max(0.0, deadline - time.monotonic()))
            except TimeoutError:
                return
            except (ConnectionClosed, OSError):
                self._lost()
                return
            if not isinstance(reply, str):
                continue
            try:
                r = json.loads(reply)
            except ValueError:
                continue
            if "ack" in r:
                self._acknowledge(int(r["ack"]))
            elif "error" in r:
                if "seq" in r:
                    self.refused.add(int(r["seq"]))
                else:
                    self.refusals_unacknowledged += 1

    def drain(self, seconds):
        """Waits up to `seconds` until everything sent is acknowledged (the old form:
        reads the last refusals for 0.3 s)."""
        deadline = time.monotonic() + (seconds if self.acknowledged else 0.3)
        while time.monotonic() < deadline and (self.pending or not self.acknowledged):
            self.poll(min(0.05, max(0.0, deadline - time.monotonic())))
            if self.ws is None:
                time.sleep(self.retry_s)

    def close(self):
        if self.ws is not None:
            try:
                self.ws.close()
            except Exception:  # noqa: BLE001 - closing a broken socket
                pass
            self.ws = None

    def counts(self):
        """What was refused, reconnected, resent and left unacknowledged."""
        return {
            "refusals": len(self.refused) + self.refusals_unacknowledged,
            "reconnects": self.reconnects,
            "resent": self.resent,
            "unacked_valid": sum(1 for _, _, v in self.pending if v)
            if self.acknowledged else None,
            "acked": self.acked,
            "producer": self.producer,
            "form": PROTOCOL if self.acknowledged else "unacknowledged",
        }
