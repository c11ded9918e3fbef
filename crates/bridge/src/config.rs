//! The `bridge.zenoh` config: Zenoh mode and endpoints, and which topics cross.

use std::collections::BTreeSet;

use serde::Deserialize;

use super::BridgeError;

/// How the bridge's Zenoh session joins the network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum BridgeMode {
    /// Talks directly to other peers (listen and/or connect endpoints).
    #[default]
    Peer,
    /// Talks through a Zenoh router (`connect` = the router's endpoint).
    Client,
}

/// One bridged topic.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopicSpec {
    /// The topic, also the bridge's port name (rename it to a local topic with the
    /// manifest's `publish`/`subscribe` maps) and the last part of the Zenoh key.
    pub topic: String,
    /// Message type, `Skeleton` or `ambit::Skeleton`.
    #[serde(rename = "type")]
    pub type_name: String,
}

fn default_queue() -> usize {
    64
}

/// Config of a `bridge.zenoh` actor.
///
/// ```toml
/// config = { mode = "peer", domain = "lab", listen = ["tcp/127.0.0.1:7450"],
///            export = [{ topic = "kinect/blob", type = "Blob256" }],
///            import = [{ topic = "walk/command", type = "WalkCommand" }] }
/// ```
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeConfig {
    /// `peer` (default) or `client`.
    #[serde(default)]
    pub mode: BridgeMode,
    /// Zenoh key domain shared by every host: keys are `ambit/<domain>/<topic>`.
    pub domain: String,
    /// Endpoints to connect to (`tcp/host:port`); retried until they answer, and again
    /// after the other side restarts.
    #[serde(default)]
    pub connect: Vec<String>,
    /// Endpoints to listen on (`tcp/host:port`), peer mode only.
    #[serde(default)]
    pub listen: Vec<String>,
    /// Topics sent from the local bus to Zenoh.
    #[serde(default)]
    pub export: Vec<TopicSpec>,
    /// Topics received from Zenoh onto the local bus.
    #[serde(default)]
    pub import: Vec<TopicSpec>,
    /// Samples an imported topic can hold between two ticks (older ones are kept, newer
    /// ones counted as `overflow` and lost). Default 64.
    #[serde(default = "default_queue")]
    pub queue: usize,
    /// Also discover peers by UDP multicast (default false: only the endpoints given).
    #[serde(default)]
    pub multicast_scouting: bool,
}

pub(crate) fn check_endpoint(field: &str, e: &str) -> Result<(), BridgeError> {
    let ok = e
        .strip_prefix("tcp/")
        .and_then(|rest| rest.rsplit_once(':'))
        .is_some_and(|(host, port)| !host.is_empty() && port.parse::<u16>().is_ok());
    if ok {
        Ok(())
    } else {
        Err(BridgeError::Config(format!(
            "{field}: endpoint `{e}` is not `tcp/<host>:<port>` (hint: this build has Zenoh's TCP transport only, e.g. \"tcp/127.0.0.1:7447\")"
        )))
    }
}

fn check_topic(list: &str, t: &str) -> Result<(), BridgeError> {
    let bad = t.is_empty()
        || t.starts_with('/')
        || t.ends_with('/')
        || t.contains("//")
        || t.chars()
            .any(|c| matches!(c, '*' | '$' | '#' | '?') || c.is_whitespace());
    if bad {
        return Err(BridgeError::Config(format!(
            "{list}: topic `{t}` is not a plain key (hint: non-empty segments separated by `/`, no `*`, `$`, `#`, `?` or spaces)"
        )));
    }
    Ok(())
}

impl BridgeConfig {
    /// Checks everything that can be checked before a session opens.
    pub fn validate(&self) -> Result<(), BridgeError> {
        check_topic("domain", &self.domain)?;
        if self.domain.contains('/') {
            return Err(BridgeError::Config(format!(
                "domain `{}` must be one key segment (no `/`)",
                self.domain
            )));
        }
        for e in &self.connect {
            check_endpoint("connect", e)?;
        }
        for e in &self.listen {
            check_endpoint("listen", e)?;
        }
        if self.mode == BridgeMode::Client {
            if self.connect.is_empty() {
                return Err(BridgeError::Config(
                    "mode = \"client\" needs connect = [\"tcp/<router>:<port>\"]".into(),
                ));
            }
            if !self.listen.is_empty() {
                return Err(BridgeError::Config(
                    "mode = \"client\" cannot listen (hint: use mode = \"peer\" or remove listen)"
                        .into(),
                ));
            }
        }
        if self.export.is_empty() && self.import.is_empty() {
            return Err(BridgeError::Config(
                "nothing to bridge (hint: add export = [{ topic, type }] or import = [...])".into(),
            ));
        }
        if self.queue == 0 {
            return Err(BridgeError::Config("queue must be at least 1".into()));
        }
        let mut seen = BTreeSet::new();
        for (list, specs) in [("export", &self.export), ("import", &self.import)] {
            for s in specs {
                check_topic(list, &s.topic)?;
                if !seen.insert(s.topic.as_str()) {
                    return Err(BridgeError::Config(format!(
                        "topic `{}` is listed twice (or both exported and imported); a bridge \
                         that imports and exports one topic would send back what it received \
                         (hint: bridge each topic in one direction)",
                        s.topic
                    )));
                }
            }
        }
        Ok(())
    }

    /// The Zenoh session configuration.
    pub fn zenoh_config(&self) -> Result<zenoh::Config, BridgeError> {
        let mut c = zenoh::Config::default();
        let json = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
        let mode = match self.mode {
            BridgeMode::Peer => "\"peer\"",
            BridgeMode::Client => "\"client\"",
        };
        let entries = [
            ("mode", mode.to_string()),
            ("connect/endpoints", json(&self.connect)),
            ("listen/endpoints", json(&self.listen)),
            (
                "scouting/multicast/enabled",
                self.multicast_scouting.to_string(),
            ),
            // Reconnect quickly after the other side restarts.
            (
                "connect/retry",
                "{ period_init_ms: 100, period_max_ms: 1000, period_increase_factor: 2 }".into(),
            ),
        ];
        for (key, value) in entries {
            c.insert_json5(key, &value)
                .map_err(|e| BridgeError::Zenoh {
                    what: format!("config `{key}` = {value}"),
                    reason: e.to_string(),
                })?;
        }
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> BridgeConfig {
        toml::from_str(s).unwrap()
    }

    const OK: &str = r#"
        domain = "lab"
        listen = ["tcp/127.0.0.1:7450"]
        export = [{ topic = "kinect/blob", type = "Blob256" }]
        import = [{ topic = "walk/command", type = "WalkCommand" }]
    "#;

    #[test]
    fn a_good_config_passes_and_builds_a_zenoh_config() {
        let c = parse(OK);
        assert_eq!(c.mode, BridgeMode::Peer);
        assert_eq!(c.queue, 64);
        c.validate().unwrap();
        c.zenoh_config().unwrap();
    }

    #[test]
    fn bad_configs_are_refused_with_a_hint() {
        let cases = [
            (
                OK.replace("tcp/127.0.0.1:7450", "udp/127.0.0.1:7450"),
                "TCP transport only",
            ),
            (
                OK.replace("tcp/127.0.0.1:7450", "tcp/127.0.0.1"),
                "tcp/<host>:<port>",
            ),
            (
                OK.replace("walk/command", "kinect/blob"),
                "both exported and imported",
            ),
            (OK.replace("kinect/blob", "kinect/*"), "plain key"),
            (
                format!("mode = \"client\"\nconnect = [\"tcp/127.0.0.1:1\"]\n{OK}"),
                "cannot listen",
            ),
            (format!("mode = \"client\"\n{OK}"), "needs connect"),
            ("domain = \"lab\"".to_string(), "nothing to bridge"),
        ];
        for (text, want) in cases {
            let e = parse(&text).validate().unwrap_err().to_string();
            assert!(e.contains(want), "{text}: {e}");
        }
    }

    #[test]
    fn unknown_fields_are_errors() {
        assert!(toml::from_str::<BridgeConfig>("domain = \"a\"\nmodee = \"peer\"").is_err());
        assert!(toml::from_str::<BridgeConfig>("domain = \"a\"\nmode = \"router\"").is_err());
    }
}
