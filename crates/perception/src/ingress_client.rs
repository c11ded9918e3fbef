//! One WebSocket client of the context ingress, on its own thread: the handshake (and
//! the token check of [`super::ingress_token`]), then text frames routed to the Kinect
//! JSON or JSON-LD parser, subscriptions, and error frames for everything refused
//! (protocol in [`super::ingress`]).

use super::body_frame::BodyFrame;
use super::context_doc::to_context_document;
use super::context_document::ContextDocument;
use super::ingress::{Ingested, MAX_FRAME, REASONS, Shared, UNAUTHORIZED};
use super::ingress_token::{TokenCheck, check_token, presented_token};
use super::kinect_json::parse_kinect_frame;
use crossbeam_queue::ArrayQueue;
use serde::Deserialize;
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
    let mut outbox: Option<Arc<ArrayQueue<String>>> = None;
    let mut bodies = BodyFrame::default();
    let mut document = ContextDocument::default();
    while !shared.stop.load(Ordering::Relaxed) {
        if let Some(o) = &outbox {
            while let Some(json) = o.pop() {
                if ws.send(WsMessage::text(json)).is_err() {
                    return;
                }
            }
        }
        let msg = match ws.read() {
            Ok(m) => m,
            Err(tungstenite::Error::Io(e))
                if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) =>
            {
                continue;
            }
            Err(_) => break, // closed or broken: this client only
        };
        let reply = match msg {
            WsMessage::Text(text) => handle_text(
                text.as_str(),
                shared,
                &mut bodies,
                &mut document,
                &mut outbox,
            ),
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
    }
    unsubscribe(shared, &outbox);
    let _ = close(&mut ws);
}

fn close(ws: &mut WebSocket<TcpStream>) -> tungstenite::Result<()> {
    ws.close(None)?;
    ws.flush()
}

fn unsubscribe(shared: &Shared, outbox: &Option<Arc<ArrayQueue<String>>>) {
    if let (Some(o), Ok(mut subs)) = (outbox, shared.subscribers.lock()) {
        subs.retain(|(_, q)| !Arc::ptr_eq(q, o));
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
fn subscribe(text: &str, shared: &Shared, outbox: &mut Option<Arc<ArrayQueue<String>>>) -> String {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Subscribe {
        subscribe: String,
    }
    match serde_json::from_str::<Subscribe>(text) {
        Ok(s) => {
            let q = outbox
                .get_or_insert_with(|| Arc::new(ArrayQueue::new(64)))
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

fn handle_text(
    text: &str,
    shared: &Shared,
    bodies: &mut BodyFrame,
    document: &mut ContextDocument,
    outbox: &mut Option<Arc<ArrayQueue<String>>>,
) -> Option<String> {
    if text.len() > MAX_FRAME {
        return Some(refuse(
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
            Err(e) => return Some(refuse(shared, reason_index(e.reason()), &e.to_string())),
        }
    } else if text.contains("\"bodies\"") {
        match parse_kinect_frame(text, bodies) {
            Ok(info) => {
                bodies.stamp_ns = info
                    .stamp_ns
                    .unwrap_or_else(|| shared.epoch.elapsed().as_nanos() as u64);
                Ingested::Bodies(*bodies)
            }
            Err(e) => return Some(refuse(shared, reason_index(e.reason()), &e.to_string())),
        }
    } else if text.contains("\"subscribe\"") {
        return Some(subscribe(text, shared, outbox));
    } else {
        return Some(refuse(
            shared,
            8,
            "expected a Kinect frame {\"bodies\": [...]}, a JSON-LD document {\"@context\": ...} or {\"subscribe\": \"topic\"}",
        ));
    };
    let now_ns = shared.epoch.elapsed().as_nanos() as u64;
    let allowed = shared
        .bucket
        .lock()
        .map(|mut b| b.try_acquire(now_ns))
        .unwrap_or(false);
    if !allowed {
        return Some(refuse(
            shared,
            9,
            "over the ingress rate: slow down (see results.ingress.throttled)",
        ));
    }
    if shared.queue.push(ingested).is_err() {
        return Some(refuse(shared, 10, "the bus side is behind: retry later"));
    }
    shared.counters.accepted.fetch_add(1, Ordering::Relaxed);
    std::sync::atomic::fence(Ordering::SeqCst);
    if shared.waiting.swap(false, Ordering::SeqCst)
        && let Some(t) = shared.waiter.get()
    {
        t.unpark();
    }
    None
}
