//! `bridge.zenoh`: the actor that ticks the lanes.
//!
//! Ports: one per bridged topic, named after the topic (rename with the manifest's
//! `publish`/`subscribe` maps): a subscriber per `export` entry, a publisher per
//! `import` entry. The Zenoh session opens in `start`; Zenoh's own threads receive, and
//! the tick only moves samples between lock-free queues and the bus.

use ambit_runtime::{Actor, ActorError, Context, Ports};
use serde_json::json;

use super::config::BridgeConfig;
use super::lane::{Lane, export_lane, import_lane};
use super::link::ZenohLink;

/// The `bridge.zenoh` actor. Results: `{"bridge": {"<name>": {"origin", "topics": [..]}}}`
/// with per topic `sent` (export) or `received`, `lost` (header sequence gaps),
/// `refused`, `overflow`, `senders_joined`, `sender_restarts` (import).
pub struct ZenohBridge {
    config: BridgeConfig,
    lanes: Vec<Box<dyn Lane>>,
    link: Option<ZenohLink>,
    name: String,
}

impl Actor for ZenohBridge {
    const KIND: &'static str = "bridge.zenoh";
    type Config = BridgeConfig;

    fn new(config: BridgeConfig, ports: &mut Ports) -> Result<Self, ActorError> {
        config
            .validate()
            .map_err(|e| ActorError::Config(e.to_string()))?;
        let mut lanes = Vec::with_capacity(config.export.len() + config.import.len());
        for spec in &config.export {
            lanes.push(export_lane(spec, ports)?);
        }
        for spec in &config.import {
            lanes.push(import_lane(spec, ports)?);
        }
        Ok(Self {
            config,
            lanes,
            link: None,
            name: String::new(),
        })
    }

    fn start(&mut self, ctx: &mut Context) -> Result<(), ActorError> {
        self.name = ctx.name().to_string();
        let link = ZenohLink::open(&self.config).map_err(|e| ActorError::other(e.to_string()))?;
        for lane in &mut self.lanes {
            lane.attach(&link, &self.config.domain, self.config.queue)
                .map_err(|e| ActorError::other(format!("topic `{}`: {e}", lane.topic())))?;
        }
        tracing::info!(
            "bridge.zenoh `{}`: session {:#018x}, domain `{}`, connect {:?}, listen {:?}",
            self.name,
            link.origin(),
            self.config.domain,
            self.config.connect,
            self.config.listen
        );
        self.link = Some(link);
        Ok(())
    }

    fn tick(&mut self, _ctx: &mut Context) -> Result<(), ActorError> {
        for lane in &mut self.lanes {
            lane.pump()?;
        }
        Ok(())
    }

    fn stop(&mut self, _ctx: &mut Context) {
        // Hand over what is still queued, then close the session so peers see this
        // bridge leave at once rather than after a lease timeout.
        for lane in &mut self.lanes {
            let _ = lane.pump();
        }
        if let Some(link) = &self.link {
            link.close();
        }
    }

    fn results(&self) -> Option<serde_json::Value> {
        let topics: Vec<_> = self.lanes.iter().map(|l| l.report()).collect();
        Some(json!({
            "bridge": {
                self.name.clone(): {
                    "origin": self.link.as_ref().map(|l| format!("{:#018x}", l.origin())),
                    "domain": self.config.domain,
                    "topics": topics,
                }
            }
        }))
    }
}
