//! Panics inside an actor's tick are logged in one line, without a backtrace.
//!
//! The scheduler catches a tick's panic and applies the actor's supervision policy, so
//! the panic is an event, not a crash. Capturing a backtrace for it (`RUST_BACKTRACE=1`)
//! would symbolise on the scheduler thread: in a debug build that took hundreds of ms
//! and mapped ~150 MB of debug info, and every other actor of the thread missed its
//! deadlines (`ambit soak`: 136 misses, start jitter p99 169 ms). Panics anywhere else
//! still go to the previous hook unchanged.

use std::cell::Cell;
use std::sync::Once;

thread_local! {
    static IN_TICK: Cell<bool> = const { Cell::new(false) };
}

static INSTALL: Once = Once::new();

/// Installs the hook once per process (keeping the previous one for other panics).
pub fn install() {
    INSTALL.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if IN_TICK.with(Cell::get) {
                tracing::error!("actor panicked: {info}");
            } else {
                previous(info);
            }
        }));
    });
}

/// Runs `f` (an actor's tick) with panics reported by the quiet hook.
pub fn in_tick<R>(f: impl FnOnce() -> R) -> R {
    /// Clears the flag on return and while unwinding out of `f`.
    struct Clear;
    impl Drop for Clear {
        fn drop(&mut self) {
            IN_TICK.with(|t| t.set(false));
        }
    }
    IN_TICK.with(|t| t.set(true));
    let _clear = Clear;
    f()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_flag_is_set_inside_and_cleared_after_a_panic_unwinds() {
        install();
        assert!(in_tick(|| IN_TICK.with(Cell::get)));
        let r = std::panic::catch_unwind(|| in_tick(|| panic!("injected")));
        assert!(r.is_err());
        assert!(
            !IN_TICK.with(Cell::get),
            "a later panic elsewhere gets the full hook"
        );
    }
}
