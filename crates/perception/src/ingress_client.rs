//! One WebSocket client of the context ingress, on its own thread: the handshake (and
//! the token check of [`super::ingress_token`]), then text frames routed to the Kinect
//! JSON or JSON-LD parser, subscriptions, and error frames for everything refused
//! (protocol in [`super::ingress`]); for a producer of the acknowledged form, its
//! `hello`, sequence numbers, duplicates and acknowledgements ([`super::ingress_ack`]).

use super::body_frame::BodyFrame;
use super::context_doc::to_context_document;
use super::context_document::ContextDocument;
use super::ingress::{Ingested, MAX_FRAME, PROTOCOL, REASONS, Shared, UNAUTHORIZED};
use super::ingress_ack::{PROTOCOL as ACK_PROTOCOL, Receipt};
use super::ingress_outbox::{Outbox, SLOT_BYTES, SLOTS};
use super::ingress_token::{TokenCheck, check_token, presented_token};
use super::kinect_json::parse_kinect_frame;
use serde::Deserialize;
use serde_json::value::RawValue;
use std::io::ErrorKind;
use std::net::TcpStream;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};
use tungstenite::handshake::server::{Request, Response};
use tungstenite::protocol::WebSocketConfig;
use tungstenite::protocol::frame::CloseFrame;
use tungstenite::protocol::frame::coding::CloseCode;
use tungstenite::{Message as WsMessage, WebSocket};

/// This thread's CPU time so far, ns: the first field of Linux's
/// `/proc/thread-self/schedstat`; 0 elsewhere.
pub(super) fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

/// Serves one client until it closes, breaks the protocol or the server stops.
pub(super) fn serve_client(stream: TcpStream, shared: &Shared) {
    // Blocking reads with a short timeout, so the thread notices shutdown and outbox data.
    let _ = stream.set_nonblocking(false);
    let _ = stream.set_read_timeout(Some(Duration::from_millis(20)));
    let _ = stream.set_nodelay(true);
    // Frames up to 1 MiB are read whole so that 64 KiB..1 MiB get an error frame and
    // the connection stays up; beyond that tungstenite closes it (1009).
    let config = WebSocketConfig::default()
        .max_message_size(Some(1 << 20))
        .max_frame_size(Some(1 << 20));
    let mut presented = None;
    let capture = |req: &Request, resp: Response| {
        presented = presented_token(req);
        Ok(resp)
    };
    let mut ws = match tungstenite::accept_hdr_with_config(stream, capture, Some(config)) {
        Ok(ws) => ws,
        Err(e) => {
            tracing::debug!("ingress: handshake failed: {e}");
            return;
        }
    };
    let check = check_token(shared.token.as_deref(), presented.as_deref());
    if check != TokenCheck::Allowed {
        // Nothing of this client is read: close at once with the reason (1008).
        shared.counters.rejected.fetch_add(1, Ordering::Relaxed);
        shared.counters.by_reason[UNAUTHORIZED].fetch_add(1, Ordering::Relaxed);
        tracing::warn!("ingress: refusing a client: {}", check.close_reason());
        let frame = CloseFrame {
            code: CloseCode::Policy,
            reason: check.close_reason().into(),
        };
        let _ = ws.close(Some(frame)).and_then(|()| ws.flush());
        // Wait briefly for the client's close reply so the frame is not lost to a reset.
        let deadline = Instant::now() + Duration::from_millis(500);
        while Instant::now() < deadline {
            match ws.read() {
                Err(tungstenite::Error::Io(e))
                    if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(_) => break,
                Ok(_) => {} // data after the refusal: discarded unread
            }
        }
        return;
    }
    let mut c = Connection {
        shared,
        outbox: None,
        bodies: BodyFrame::default(),
        document: ContextDocument::default(),
        form: Form::Unknown,
        acked: 0,
        acked_at: Instant::now(),
    };
    let mut spare = String::with_capacity(SLOT_BYTES);
    while !shared.stop.load(Ordering::Relaxed) {
        if let Some(o) = &c.outbox {
            while o.take(&mut spare) {
                // The copy is this thread's; `spare` keeps its buffer for the ring.
                if ws.send(WsMessage::text(spare.as_str())).is_err() {
                    return c.end(&mut ws);
                }
            }
        }
        let msg = match ws.read() {
            Ok(m) => m,
            Err(tungstenite::Error::Io(e))
                if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) =>
            {
                if c.send_ack(&mut ws, true).is_err() {
                    break;
                }
                continue;
            }
            Err(_) => break, // closed or broken: this client only
        };
        let reply = match msg {
            WsMessage::Text(text) => c.handle(text.as_str()),
            WsMessage::Binary(_) => Some(refuse(
                shared,
                7,
                "binary frames are not accepted: send JSON as a text frame",
            )),
            WsMessage::Close(_) => break,
            _ => None, // ping/pong handled by tungstenite
        };
        if let Some(r) = reply
            && ws.send(WsMessage::text(r)).is_err()
        {
            break;
        }
        if c.send_ack(&mut ws, false).is_err() {
            break;
        }
    }
    c.end(&mut ws)
}

/// Which form of the protocol a connection speaks (decided by its first frame).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Form {
    /// No frame yet.
    Unknown,
    /// The old form: bare frames, no acknowledgements.
    Unacknowledged,
    /// `hello` said: producer slot.
    Acknowledged(usize),
}

/// Shortest interval between two acknowledgements while frames stream in.
const ACK_EVERY: Duration = Duration::from_millis(5);

/// One connection's state.
struct Connection<'a> {
    shared: &'a Shared,
    outbox: Option<Arc<Outbox>>,
    bodies: BodyFrame,
    document: ContextDocument,
    form: Form,
    /// The last acknowledgement sent, and when.
    acked: u64,
    acked_at: Instant,
}

impl Connection<'_> {
    /// Handles one text frame; the reply to send, if any.
    fn handle(&mut self, text: &str) -> Option<String> {
        let shared = self.shared;
        if let Form::Acknowledged(slot) = self.form {
            return self.handle_sequenced(text, slot);
        }
        if self.form == Form::Unknown && text.contains("\"hello\"") {
            return Some(self.hello(text));
        }
        if self.form == Form::Unknown && !text.contains("\"subscribe\"") {
            self.form = Form::Unacknowledged;
            shared
                .counters
                .unacknowledged_connections
                .fetch_add(1, Ordering::Relaxed);
        }
        match handle_text(
            text,
            shared,
            &mut self.bodies,
            &mut self.document,
            &mut self.outbox,
            Some(Receipt::NONE),
        ) {
            Outcome::Reply(r) => Some(r),
            Outcome::Duplicate => None,
            Outcome::Queued => {
                shared
                    .counters
                    .unacknowledged_accepted
                    .fetch_add(1, Ordering::Relaxed);
                None
            }
            Outcome::Full(_) => Some(refuse(shared, 10, "the bus side is behind: retry later")),
        }
    }

    /// `{"hello": "ambit.ack/1", "producer": "<id>"}`: attaches the producer identity and
    /// answers `{"welcome": "ambit.ack/1", "producer": .., "acked": n}`.
    fn hello(&mut self, text: &str) -> String {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Hello {
            hello: String,
            producer: String,
        }
        let shared = self.shared;
        let h = match serde_json::from_str::<Hello>(text) {
            Ok(h) => h,
            Err(e) => {
                return refuse(
                    shared,
                    PROTOCOL,
                    &format!(
                        "hello: {e}: give {{\"hello\": \"{ACK_PROTOCOL}\", \"producer\": \"<id>\"}}"
                    ),
                );
            }
        };
        if h.hello != ACK_PROTOCOL {
            return refuse(
                shared,
                PROTOCOL,
                &format!(
                    "hello: protocol {:?} is not known here: speak {ACK_PROTOCOL:?}",
                    h.hello
                ),
            );
        }
        match shared.producers.attach(&h.producer) {
            Ok(slot) => {
                self.form = Form::Acknowledged(slot);
                shared
                    .counters
                    .acknowledged_connections
                    .fetch_add(1, Ordering::Relaxed);
                self.acked = shared.producers.slots[slot].ack();
                self.acked_at = Instant::now();
                serde_json::json!({ "welcome": ACK_PROTOCOL, "producer": h.producer, "acked": self.acked })
                    .to_string()
            }
            Err(e) => refuse(shared, PROTOCOL, &format!("hello: {e}")),
        }
    }

    /// `{"seq": n, "msg": ...}` from an acknowledged producer (or a subscription).
    fn handle_sequenced(&mut self, text: &str, slot: usize) -> Option<String> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Sequenced<'a> {
            seq: u64,
            #[serde(borrow)]
            msg: &'a RawValue,
        }
        let shared = self.shared;
        if !text.contains("\"seq\"") && text.contains("\"subscribe\"") {
            return Some(subscribe(text, shared, &mut self.outbox));
        }
        let s = &shared.producers.slots[slot];
        let m = match serde_json::from_str::<Sequenced>(text) {
            Ok(m) => m,
            // A well-formed start `{"seq":n,` with a broken message: refused as the
            // message's syntax error, under its number.
            Err(e) if leading_seq(text).is_some() => {
                // Refused again if it is a resend: a refusal puts nothing on the bus, and
                // the first one may have died with a killed ingress.
                let seq = leading_seq(text).unwrap_or(0);
                if seq <= s.handled.load(Ordering::Relaxed) {
                    shared.counters.duplicates.fetch_add(1, Ordering::Relaxed);
                } else {
                    s.handled.store(seq, Ordering::Relaxed);
                }
                let detail = format!("{}:{}: {e}", e.line(), e.column());
                return Some(with_seq(refuse(shared, 0, &detail), seq));
            }
            Err(e) => {
                return Some(refuse(
                    shared,
                    PROTOCOL,
                    &format!(
                        "{}:{}: {e}: after hello every frame is {{\"seq\": n, \"msg\": <frame or document>}}",
                        e.line(),
                        e.column()
                    ),
                ));
            }
        };
        // A resend of a frame already on the bus or refused: never published again, but
        // refused again if it is bad (the first refusal may have died with a killed
        // ingress; a refusal puts nothing on the bus).
        let duplicate = m.seq <= s.handled.load(Ordering::Relaxed);
        if duplicate {
            shared.counters.duplicates.fetch_add(1, Ordering::Relaxed);
        }
        let receipt = Receipt::new(slot, m.seq);
        let (mut reply, mut queued) = (None, false);
        match handle_text(
            m.msg.get(),
            shared,
            &mut self.bodies,
            &mut self.document,
            &mut self.outbox,
            (!duplicate).then_some(receipt),
        ) {
            Outcome::Reply(r) => reply = Some(r),
            Outcome::Queued => queued = true,
            Outcome::Duplicate => return None,
            Outcome::Full(mut item) => {
                // A full queue holds this producer back (its frames wait in the socket)
                // rather than refusing what it would have to resend.
                while !shared.stop.load(Ordering::Relaxed) {
                    std::thread::sleep(Duration::from_millis(1));
                    match shared.queue.push((item, receipt)) {
                        Ok(()) => {
                            admitted(shared);
                            queued = true;
                            break;
                        }
                        Err((back, _)) => item = back,
                    }
                }
            }
        }
        if queued {
            s.queued.store(m.seq, Ordering::Relaxed);
        }
        if queued || reply.is_some() {
            s.handled.store(m.seq, Ordering::Relaxed);
        }
        reply.map(|r| with_seq(r, m.seq))
    }

    /// Sends the cumulative acknowledgement `{"ack": n}` when it advanced (at most every
    /// [`ACK_EVERY`] while frames stream in; at once when `idle`).
    fn send_ack(&mut self, ws: &mut WebSocket<TcpStream>, idle: bool) -> tungstenite::Result<()> {
        let Form::Acknowledged(slot) = self.form else {
            return Ok(());
        };
        let ack = self.shared.producers.slots[slot].ack();
        if ack > self.acked && (idle || self.acked_at.elapsed() >= ACK_EVERY) {
            ws.send(WsMessage::text(format!("{{\"ack\":{ack}}}")))?;
            self.acked = ack;
            self.acked_at = Instant::now();
        }
        Ok(())
    }

    /// Ends the connection: unsubscribes, lets the identity attach again, closes.
    fn end(&mut self, ws: &mut WebSocket<TcpStream>) {
        unsubscribe(self.shared, &self.outbox);
        if let Form::Acknowledged(slot) = self.form {
            self.shared.producers.slots[slot].detach();
        }
        let _ = close(ws);
    }
}

/// The `n` of a frame that starts exactly `{"seq":n,` (the form producers write).
fn leading_seq(text: &str) -> Option<u64> {
    let rest = text.strip_prefix("{\"seq\":")?;
    let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
    if digits == 0 || rest.as_bytes().get(digits) != Some(&b',') {
        return None;
    }
    rest[..digits].parse().ok()
}

/// `{"error": .., "detail": ..}` with the refused frame's `"seq": n` added.
fn with_seq(reply: String, seq: u64) -> String {
    match reply.strip_suffix('}') {
        Some(head) => format!("{head},\"seq\":{seq}}}"),
        None => reply,
    }
}

fn close(ws: &mut WebSocket<TcpStream>) -> tungstenite::Result<()> {
    ws.close(None)?;
    ws.flush()
}

fn unsubscribe(shared: &Shared, outbox: &Option<Arc<Outbox>>) {
    if let (Some(o), Ok(mut subs)) = (outbox, shared.subscribers.lock()) {
        subs.retain(|(_, q)| !Arc::ptr_eq(q, o));
        // Its drops stay in the report after it is gone (once, however many topics).
        shared
            .counters
            .outbox_dropped_closed
            .fetch_add(o.dropped(), Ordering::Relaxed);
        shared
            .subscriber_count
            .store(subs.len() as u64, Ordering::Relaxed);
    }
}

/// Counts a refusal and builds its error frame.
fn refuse(shared: &Shared, reason: usize, detail: &str) -> String {
    shared.counters.rejected.fetch_add(1, Ordering::Relaxed);
    shared.counters.by_reason[reason].fetch_add(1, Ordering::Relaxed);
    serde_json::json!({ "error": REASONS[reason], "detail": detail }).to_string()
}

fn reason_index(r: &str) -> usize {
    REASONS.iter().position(|x| *x == r).unwrap_or(4)
}

/// `{"subscribe": "topic"}`: adds this client's outbox to the topic's subscribers.
fn subscribe(text: &str, shared: &Shared, outbox: &mut Option<Arc<Outbox>>) -> String {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Subscribe {
        subscribe: String,
    }
    match serde_json::from_str::<Subscribe>(text) {
        Ok(s) => {
            let q = outbox
                .get_or_insert_with(|| Arc::new(Outbox::new(SLOTS, SLOT_BYTES)))
                .clone();
            if let Ok(mut subs) = shared.subscribers.lock() {
                subs.push((s.subscribe.clone(), q));
                shared
                    .subscriber_count
                    .store(subs.len() as u64, Ordering::Relaxed);
            }
            serde_json::json!({ "subscribed": s.subscribe }).to_string()
        }
        Err(e) => refuse(shared, 0, &format!("{}:{}: {e}", e.line(), e.column())),
    }
}

/// What became of one message.
#[allow(clippy::large_enum_variant)] // the message back, inline: no allocation per frame
enum Outcome {
    /// Refused (or a subscription answered): the reply.
    Reply(String),
    /// On the queue to the bus side.
    Queued,
    /// Valid, but the queue is full: the message back.
    Full(Ingested),
    /// Valid, and a resend of one handled already: not queued.
    Duplicate,
}

/// Counts a queued message and wakes a parked bus side.
fn admitted(shared: &Shared) {
    shared.counters.accepted.fetch_add(1, Ordering::Relaxed);
    std::sync::atomic::fence(Ordering::SeqCst);
    if shared.waiting.swap(false, Ordering::SeqCst)
        && let Some(t) = shared.waiter.get()
    {
        t.unpark();
    }
}

/// Routes, parses and queues one message (`receipt` `None`: a duplicate, parsed to be
/// refused again if bad, never queued).
fn handle_text(
    text: &str,
    shared: &Shared,
    bodies: &mut BodyFrame,
    document: &mut ContextDocument,
    outbox: &mut Option<Arc<Outbox>>,
    receipt: Option<Receipt>,
) -> Outcome {
    let refused = Outcome::Reply;
    if text.len() > MAX_FRAME {
        return refused(refuse(
            shared,
            6,
            &format!("frame is {} bytes, at most {MAX_FRAME}", text.len()),
        ));
    }
    // Cheap routing by the keys present (one scan for a Kinect frame's hot path), then
    // a strict parse by the right parser.
    let ingested = if text.contains("\"@context\"") {
        match to_context_document(text, document) {
            Ok(()) => {
                document.stamp_ns = shared.epoch.elapsed().as_nanos() as u64;
                Ingested::Context(*document)
            }
            Err(e) => return refused(refuse(shared, reason_index(e.reason()), &e.to_string())),
        }
    } else if text.contains("\"bodies\"") {
        match parse_kinect_frame(text, bodies) {
            Ok(info) => {
                bodies.stamp_ns = info
                    .stamp_ns
                    .unwrap_or_else(|| shared.epoch.elapsed().as_nanos() as u64);
                Ingested::Bodies(*bodies)
            }
            Err(e) => return refused(refuse(shared, reason_index(e.reason()), &e.to_string())),
        }
    } else if text.contains("\"subscribe\"") {
        return refused(subscribe(text, shared, outbox));
    } else {
        return refused(refuse(
            shared,
            8,
            "expected a Kinect frame {\"bodies\": [...]}, a JSON-LD document {\"@context\": ...} or {\"subscribe\": \"topic\"}",
        ));
    };
    let Some(receipt) = receipt else {
        return Outcome::Duplicate;
    };
    let now_ns = shared.epoch.elapsed().as_nanos() as u64;
    let allowed = shared
        .bucket
        .lock()
        .map(|mut b| b.try_acquire(now_ns))
        .unwrap_or(false);
    if !allowed {
        return refused(refuse(
            shared,
            9,
            "over the ingress rate: slow down (see results.ingress.throttled)",
        ));
    }
    if let Err((back, _)) = shared.queue.push((ingested, receipt)) {
        return Outcome::Full(back);
    }
    admitted(shared);
    Outcome::Queued
}
