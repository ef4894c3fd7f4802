//! Stopping `bench stress` cleanly: SIGINT, SIGTERM and SIGHUP set a flag (instead of ending the
//! process at once and leaving the row's run going) that the suite reads while it waits for a
//! row; the row's run is then stopped ([`stop_child`]) before the suite ends.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

/// How long a row's run has to finish after SIGTERM when the suite is stopped, before SIGKILL.
pub const CHILD_GRACE: Duration = Duration::from_secs(3);

/// Set by SIGINT, SIGTERM or SIGHUP (to the signal's number) once `bench stress` has installed the
/// handlers.
pub(super) fn stop_flag() -> &'static Arc<AtomicUsize> {
    static STOP: OnceLock<Arc<AtomicUsize>> = OnceLock::new();
    STOP.get_or_init(|| {
        let flag = Arc::new(AtomicUsize::new(0));
        for sig in [
            signal_hook::consts::SIGHUP,
            signal_hook::consts::SIGINT,
            signal_hook::consts::SIGTERM,
        ] {
            let _ = signal_hook::flag::register_usize(sig, Arc::clone(&flag), sig as usize);
        }
        flag
    })
}

/// The signal that stopped the suite (0: none).
pub(super) fn stop_signal() -> usize {
    stop_flag().load(Ordering::Relaxed)
}

/// Stops a row's run: SIGTERM (it finalises its outputs), SIGKILL after [`CHILD_GRACE`].
pub(super) fn stop_child(child: &mut std::process::Child) {
    // SAFETY: kill(2) on the pid of a child not yet waited for.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
    }
    let start = Instant::now();
    while start.elapsed() < CHILD_GRACE {
        if let Ok(Some(_)) = child.try_wait() {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
}
