//! The one piece of state the input thread and the simulation thread share: the commands not yet
//! applied, behind a `parking_lot` mutex, and an atomic flag saying that there are some.
//!
//! The simulation thread reads the flag once per step ([`ControlState::is_pending`], one relaxed
//! load when nothing is pending) and takes the lock only when it is set; nothing in the step locks,
//! per particle or otherwise. While the run is paused the simulation thread sleeps on the condition
//! variable and is woken by the next command.

use parking_lot::{Condvar, Mutex};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use super::command::Command;

/// Commands waiting to be applied.
#[derive(Debug, Default)]
pub struct ControlState {
    pending: AtomicBool,
    queue: Mutex<Vec<Command>>,
    wake: Condvar,
}

impl ControlState {
    /// No command pending.
    pub fn new() -> Self {
        Self::default()
    }

    /// Queues a command (input thread) and wakes a paused simulation thread.
    pub fn send(&self, command: Command) {
        let mut queue = self.queue.lock();
        queue.push(command);
        self.pending.store(true, Ordering::Release);
        self.wake.notify_all();
    }

    /// Whether commands are waiting: the one atomic load the simulation thread does per step.
    #[inline]
    pub fn is_pending(&self) -> bool {
        self.pending.load(Ordering::Acquire)
    }

    /// Takes the waiting commands, in the order they were sent (empty, without locking, when
    /// none are pending).
    pub fn take(&self) -> Vec<Command> {
        if !self.is_pending() {
            return Vec::new();
        }
        let mut queue = self.queue.lock();
        self.pending.store(false, Ordering::Release);
        std::mem::take(&mut *queue)
    }

    /// Sleeps until a command is pending, [`Self::wake`] is called, or `timeout` has passed.
    pub fn wait(&self, timeout: Duration) {
        let mut queue = self.queue.lock();
        if queue.is_empty() {
            self.wake.wait_for(&mut queue, timeout);
        }
    }

    /// Wakes a thread in [`Self::wait`] without queuing anything (e.g. after Ctrl-C set the stop
    /// flag).
    pub fn wake(&self) {
        let _queue = self.queue.lock();
        self.wake.notify_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controls::command::Step;
    use std::sync::Arc;
    use std::time::Instant;

    #[test]
    fn commands_come_out_once_and_in_order() {
        let state = ControlState::new();
        assert!(!state.is_pending());
        assert!(state.take().is_empty());
        state.send(Command::TogglePause);
        state.send(Command::SurfaceCharge(Step::Up));
        assert!(state.is_pending());
        assert_eq!(
            state.take(),
            [Command::TogglePause, Command::SurfaceCharge(Step::Up)]
        );
        assert!(!state.is_pending());
        assert!(state.take().is_empty());
    }

    #[test]
    fn a_command_wakes_a_waiting_thread_at_once() {
        let state = Arc::new(ControlState::new());
        let waiter = {
            let state = Arc::clone(&state);
            std::thread::spawn(move || {
                let start = Instant::now();
                while !state.is_pending() {
                    state.wait(Duration::from_secs(20));
                }
                start.elapsed()
            })
        };
        std::thread::sleep(Duration::from_millis(50));
        state.send(Command::Quit);
        let waited = waiter.join().unwrap();
        assert!(waited < Duration::from_secs(5), "{waited:?}");
    }

    #[test]
    fn wait_returns_after_the_timeout_and_at_once_when_something_is_pending() {
        let state = ControlState::new();
        let start = Instant::now();
        state.wait(Duration::from_millis(30));
        assert!(start.elapsed() >= Duration::from_millis(25));
        state.send(Command::Help);
        let start = Instant::now();
        state.wait(Duration::from_secs(20));
        assert!(start.elapsed() < Duration::from_secs(1));
    }
}
