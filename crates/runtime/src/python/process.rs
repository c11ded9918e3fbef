//! The runtime's end of a Python actor's tick protocol: its control ports and its child
//! process.

use std::cell::Cell;
use std::process::{Child, Command, Stdio};
use std::rc::Rc;
use std::time::{Duration, Instant};

use ambit_schemas::{TickDone, TickRelease};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use super::{CONTROL_LIMITS, STARTUP_LIMIT, control_topic};
use crate::bus::{Bus, Pub, open_service, service_name};
use crate::error::ActorError;
use crate::metrics::TopicCounters;

/// A tick (or a stop) that runs longer than this, wall time, is taken as hung: the
/// process is killed and the actor fails.
pub const HANG_LIMIT: Duration = Duration::from_secs(10);

/// How long the waiting side sleeps at most between checks that the child still lives.
const POLL: Duration = Duration::from_millis(20);

/// What a release came to.
pub(super) enum Answer {
    /// The tick ran; `flags` are its requests to the run.
    Done(Done),
    /// The tick is still running at the end of its budget (a deadline miss).
    Late,
}

/// A finished tick.
pub(super) struct Done {
    pub flags: u32,
}

/// What the child answered, read in place from shared memory.
enum Reply {
    Ok { tick: u64, flags: u32 },
    Error { tick: u64, traceback: String },
    Ready,
    Stopped { results: String },
}

/// The control ports of one Python actor and its process.
pub(super) struct Link {
    name: String,
    release: Pub<TickRelease>,
    clock: Rc<Cell<u64>>,
    done: Subscriber<ipc::Service, TickDone, ()>,
    wake: Notifier<ipc::Service>,
    woke: Listener<ipc::Service>,
    child: Option<Child>,
    /// A released tick that has not answered yet, and when it was released.
    outstanding: Option<(u64, Instant)>,
}

fn port_error(name: &str, what: &str, reason: String) -> ActorError {
    ActorError::Port {
        port: format!("python control `{what}`"),
        topic: control_topic(name, what),
        reason,
    }
}

fn event_service(
    bus: &Bus,
    name: &str,
    what: &str,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, ActorError> {
    let full = service_name(bus.domain(), &control_topic(name, what));
    let sn = ServiceName::new(&full).map_err(|e| port_error(name, what, format!("{e:?}")))?;
    bus.node()
        .service_builder(&sn)
        .event()
        .max_notifiers(CONTROL_LIMITS.max_publishers)
        .max_listeners(CONTROL_LIMITS.max_subscribers)
        .max_nodes(CONTROL_LIMITS.max_nodes)
        .open_or_create()
        .map_err(|e| port_error(name, what, format!("cannot open `{full}`: {e:?}")))
}

impl Link {
    /// Opens actor `name`'s control services on `bus` (cleaning up after dead nodes first,
    /// e.g. a killed predecessor).
    pub fn open(bus: &Bus, name: &str) -> Result<Self, ActorError> {
        let _ = bus.node().try_cleanup_dead_nodes();
        let clock = Rc::new(Cell::new(0));
        let counters = Rc::new(TopicCounters {
            topic: control_topic(name, "release"),
            type_name: <TickRelease as ambit_schemas::Message>::TYPE_NAME,
            ..Default::default()
        });
        let release = bus
            .publisher::<TickRelease>(
                &control_topic(name, "release"),
                &CONTROL_LIMITS,
                clock.clone(),
                counters,
            )
            .map_err(|e| port_error(name, "release", e))?;
        let done = open_service::<TickDone>(
            bus.node(),
            bus.domain(),
            &control_topic(name, "done"),
            &CONTROL_LIMITS,
        )
        .and_then(|s| {
            s.subscriber_builder()
                .buffer_size(CONTROL_LIMITS.buffer)
                .create()
                .map_err(|e| format!("{e:?}"))
        })
        .map_err(|e| port_error(name, "done", e))?;
        let wake = event_service(bus, name, "release-event")?
            .notifier_builder()
            .create()
            .map_err(|e| port_error(name, "release-event", format!("{e:?}")))?;
        let woke = event_service(bus, name, "done-event")?
            .listener_builder()
            .create()
            .map_err(|e| port_error(name, "done-event", format!("{e:?}")))?;
        Ok(Self {
            name: name.to_string(),
            release,
            clock,
            done,
            wake,
            woke,
            child: None,
            outstanding: None,
        })
    }

    /// Starts the process (`interpreter -m ambit.runner`, `request` in `AMBIT_ACTOR`) and
    /// waits until it is built and started.
    pub fn spawn(&mut self, interpreter: &str, request: &str) -> Result<(), ActorError> {
        self.kill();
        // The child's stdout goes to our stderr: stdout is the CLI's (reports, JSON).
        let stdout = std::io::stderr()
            .as_fd_clone()
            .map(Stdio::from)
            .unwrap_or_else(|_| Stdio::inherit());
        let child = Command::new(interpreter)
            .args(["-m", "ambit.runner"])
            .env("AMBIT_ACTOR", request)
            .stdin(Stdio::null())
            .stdout(stdout)
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| {
                ActorError::other(format!(
                    "cannot start the Python interpreter `{interpreter}`: {e} (hint: set `python` in the actor's table or AMBIT_PYTHON to an interpreter with iceoryx2==0.10.0 and the `ambit` package: pip install ./python)"
                ))
            })?;
        self.child = Some(child);
        let until = Instant::now() + STARTUP_LIMIT;
        loop {
            match self.wait_reply(until)? {
                None => {
                    self.kill();
                    return Err(ActorError::other(format!(
                        "the Python process was not ready within {} s",
                        STARTUP_LIMIT.as_secs()
                    )));
                }
                Some(Reply::Ready) => return Ok(()),
                Some(Reply::Error { traceback, .. }) => {
                    self.kill();
                    return Err(ActorError::other(format!(
                        "python actor failed to start:\n{traceback}"
                    )));
                }
                Some(_) => {} // a predecessor's late answer
            }
        }
    }

    /// Releases `release` and waits up to `budget` (wall time) for its answer; a tick
    /// still outstanding from an earlier release is waited for first, in the same budget.
    pub fn tick(&mut self, release: TickRelease, budget: Duration) -> Result<Answer, ActorError> {
        let until = Instant::now() + budget;
        if let Some((tick, since)) = self.outstanding {
            match self.wait_tick(tick, until)? {
                Some(_) => self.outstanding = None, // its flags are stale by now
                None if since.elapsed() > HANG_LIMIT => {
                    self.kill();
                    return Err(ActorError::other(format!(
                        "python tick {tick} hung: no answer for {} s; the process was killed",
                        HANG_LIMIT.as_secs()
                    )));
                }
                None => return Ok(Answer::Late),
            }
        }
        self.send(release)?;
        match self.wait_tick(release.tick, until)? {
            Some(flags) => Ok(Answer::Done(Done { flags })),
            None if budget >= HANG_LIMIT => {
                self.kill();
                Err(ActorError::other(format!(
                    "python tick {} hung: no answer for {} s; the process was killed",
                    release.tick,
                    HANG_LIMIT.as_secs()
                )))
            }
            None => {
                self.outstanding = Some((release.tick, Instant::now()));
                Ok(Answer::Late)
            }
        }
    }

    /// Asks the process to stop and returns the JSON text of its `results()`.
    pub fn stop(&mut self, tick: u64, now_ns: u64) -> Result<String, ActorError> {
        if self.child.is_none() {
            return Ok(String::new());
        }
        self.send(TickRelease {
            tick,
            now_ns,
            command: TickRelease::STOP,
            ..Default::default()
        })?;
        let until = Instant::now() + HANG_LIMIT;
        let out = loop {
            match self.wait_reply(until) {
                Ok(Some(Reply::Stopped { results })) => break Ok(results),
                Ok(Some(Reply::Error { traceback, .. })) => {
                    break Err(ActorError::other(format!(
                        "python stop failed:\n{traceback}"
                    )));
                }
                Ok(Some(_)) => {}
                Ok(None) => break Err(ActorError::other("python stop did not answer")),
                Err(e) => break Err(e),
            }
        };
        // A stopped child exits by itself; give it a moment, then make sure.
        let exit_by = Instant::now() + Duration::from_secs(2);
        while let Some(c) = self.child.as_mut() {
            if !matches!(c.try_wait(), Ok(None)) || Instant::now() > exit_by {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        self.kill();
        out
    }

    fn send(&mut self, release: TickRelease) -> Result<(), ActorError> {
        self.clock.set(release.now_ns);
        self.release.publish(&release)?;
        self.wake
            .notify()
            .map_err(|e| port_error(&self.name, "release-event", format!("{e:?}")))?;
        Ok(())
    }

    /// Waits for the answer to `tick`; answers to earlier ticks are skipped. An error
    /// answer is the actor's error.
    fn wait_tick(&mut self, tick: u64, until: Instant) -> Result<Option<u32>, ActorError> {
        loop {
            match self.wait_reply(until)? {
                None => return Ok(None),
                Some(Reply::Ok { tick: t, flags }) if t == tick => return Ok(Some(flags)),
                Some(Reply::Error { tick: t, traceback }) if t == tick => {
                    return Err(ActorError::other(format!(
                        "python exception in tick {tick}:\n{traceback}"
                    )));
                }
                Some(_) => {}
            }
        }
    }

    /// The next answer, or `None` at `until`; an error when the process is gone.
    fn wait_reply(&mut self, until: Instant) -> Result<Option<Reply>, ActorError> {
        loop {
            if let Some(r) = self.receive()? {
                return Ok(Some(r));
            }
            if let Err(exited) = self.check_alive() {
                // It may have answered between that look and its exit (a traceback from
                // `__init__` is sent just before the process exits 1): that answer is
                // the one to report.
                return match self.receive()? {
                    Some(r) => Ok(Some(r)),
                    None => Err(exited),
                };
            }
            let now = Instant::now();
            if now >= until {
                return Ok(None);
            }
            self.woke
                .timed_wait(|_| {}, (until - now).min(POLL))
                .map_err(|e| port_error(&self.name, "done-event", format!("{e:?}")))?;
        }
    }

    fn receive(&mut self) -> Result<Option<Reply>, ActorError> {
        let Some(sample) = self
            .done
            .receive()
            .map_err(|e| port_error(&self.name, "done", format!("{e:?}")))?
        else {
            return Ok(None);
        };
        let d: &TickDone = &sample;
        let text = || {
            d.text()
                .map(str::to_string)
                .unwrap_or_else(|| format!("(unreadable text of {} bytes)", d.len))
        };
        Ok(Some(match d.status {
            TickDone::OK => Reply::Ok {
                tick: d.tick,
                flags: d.flags,
            },
            TickDone::READY => Reply::Ready,
            TickDone::STOPPED => Reply::Stopped { results: text() },
            TickDone::ERROR => Reply::Error {
                tick: d.tick,
                traceback: text(),
            },
            other => Reply::Error {
                tick: d.tick,
                traceback: format!("unknown status {other} from the Python process"),
            },
        }))
    }

    fn check_alive(&mut self) -> Result<(), ActorError> {
        let Some(c) = self.child.as_mut() else {
            return Err(ActorError::other("the Python process is not running"));
        };
        match c.try_wait() {
            Ok(None) => Ok(()),
            Ok(Some(status)) => {
                self.child = None;
                self.outstanding = None;
                Err(ActorError::other(format!(
                    "the Python process exited ({status}) (its stderr is above; `ModuleNotFoundError: ambit` means: pip install ./python into that interpreter)"
                )))
            }
            Err(e) => Err(ActorError::Io(e)),
        }
    }

    fn kill(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
        self.outstanding = None;
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        self.kill();
    }
}

/// `try_clone_to_owned` of a stream's descriptor, named for what it is used for.
trait FdClone {
    fn as_fd_clone(&self) -> std::io::Result<std::os::fd::OwnedFd>;
}

impl FdClone for std::io::Stderr {
    fn as_fd_clone(&self) -> std::io::Result<std::os::fd::OwnedFd> {
        use std::os::fd::AsFd;
        self.as_fd().try_clone_to_owned()
    }
}
