//! A Zenoh router run from the `zenoh` crate itself (a session in router mode), so
//! bridges in `client` mode have something to connect to on a machine without `zenohd`
//! (tests, a lab laptop). It routes only: it declares no keys of its own.

use zenoh::Wait;

use super::BridgeError;
use super::config::check_endpoint;

/// A running Zenoh router; it stops when closed or dropped.
pub struct ZenohRouter {
    session: zenoh::Session,
    listen: Vec<String>,
}

impl ZenohRouter {
    /// Starts a router listening on `listen` (`tcp/<host>:<port>`, at least one).
    /// Multicast scouting is off: clients and peers reach it by its endpoints only.
    pub fn start(listen: &[String]) -> Result<Self, BridgeError> {
        if listen.is_empty() {
            return Err(BridgeError::Config(
                "a router needs listen = [\"tcp/<host>:<port>\"]".into(),
            ));
        }
        for e in listen {
            check_endpoint("listen", e)?;
        }
        let mut c = zenoh::Config::default();
        let endpoints = serde_json::to_string(listen).unwrap_or_else(|_| "[]".into());
        for (key, value) in [
            ("mode", "\"router\"".to_string()),
            ("listen/endpoints", endpoints),
            ("scouting/multicast/enabled", "false".into()),
        ] {
            c.insert_json5(key, &value)
                .map_err(|e| BridgeError::Zenoh {
                    what: format!("router config `{key}` = {value}"),
                    reason: e.to_string(),
                })?;
        }
        let session = zenoh::open(c).wait().map_err(|e| BridgeError::Zenoh {
            what: format!("start a router on {listen:?} (hint: is the port taken?)"),
            reason: e.to_string(),
        })?;
        tracing::info!("zenoh router {} listening on {listen:?}", session.zid());
        Ok(Self {
            session,
            listen: listen.to_vec(),
        })
    }

    /// The endpoints it listens on.
    pub fn listen(&self) -> &[String] {
        &self.listen
    }

    /// Stops routing at once (connected clients see the router leave).
    pub fn close(self) {
        if let Err(e) = self.session.close().wait() {
            tracing::warn!("zenoh router: close: {e}");
        }
    }
}
