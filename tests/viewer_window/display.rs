//! A private X display: Debian's Xvfb on the first free display number, its screenshot, its
//! windows, and every process drawing on it ended with it.
//!
//! Xvfb runs with the Composite extension off: with it on, the viewer picks a 32-bit ARGB visual
//! for its transparent window and Mesa's software Vulkan (lavapipe) presents nothing into it (the
//! window stays black); without it the viewer takes a 24-bit visual and renders as on a desktop.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use super::xwd::Screenshot;

/// The screen the viewer opens on, px (its window takes the whole screen).
pub const SCREEN: &str = "1280x800x24";

/// A running Xvfb, ended (with every client drawing on it) when dropped.
pub struct Display {
    xvfb: Child,
    /// The display name, e.g. `:3`.
    pub name: String,
}

/// Why no display could be had: Xvfb or xwd is not installed, or Xvfb did not start.
pub struct Unavailable(pub String);

impl Display {
    /// Starts Xvfb on a free display number (it picks one and writes it to `-displayfd`).
    pub fn start() -> Result<Self, Unavailable> {
        for tool in ["Xvfb", "xwd", "xdotool"] {
            if which(tool).is_none() {
                return Err(Unavailable(format!(
                    "`{tool}` is not on PATH (Debian: apt-get install xvfb x11-apps xdotool; .ci/run does)"
                )));
            }
        }
        let mut xvfb = Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", SCREEN])
            .args(["-nolisten", "tcp", "-br", "-extension", "Composite"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| Unavailable(format!("Xvfb does not start: {e}")))?;
        let mut line = String::new();
        let read = BufReader::new(xvfb.stdout.take().expect("piped"))
            .read_line(&mut line)
            .map_err(|e| Unavailable(format!("Xvfb's display number: {e}")));
        let number = read.and_then(|_| {
            line.trim()
                .parse::<u32>()
                .map_err(|_| Unavailable(format!("Xvfb wrote no display number ({line:?})")))
        });
        let number = match number {
            Ok(n) => n,
            Err(e) => {
                let _ = xvfb.kill();
                let _ = xvfb.wait();
                return Err(e);
            }
        };
        Ok(Self {
            xvfb,
            name: format!(":{number}"),
        })
    }

    /// A screenshot of the whole screen (`xwd -root`).
    pub fn screenshot(&self) -> Screenshot {
        let output = Command::new("xwd")
            .args(["-root", "-silent", "-display", &self.name])
            .output()
            .expect("xwd runs");
        assert!(
            output.status.success(),
            "xwd: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        Screenshot::from_xwd(&output.stdout).unwrap_or_else(|e| panic!("xwd's output: {e}"))
    }

    /// The ids of the visible windows whose name matches `pattern` (`xdotool search`).
    pub fn windows(&self, pattern: &str) -> Vec<String> {
        let output = self
            .xdotool(&["search", "--onlyvisible", "--name", pattern])
            .output()
            .expect("xdotool runs");
        String::from_utf8_lossy(&output.stdout)
            .split_whitespace()
            .map(str::to_owned)
            .collect()
    }

    /// Closes window `id` as a window manager's close button would when the client holds on:
    /// the X server drops the client (`xdotool windowkill`), and the viewer exits.
    pub fn close_window(&self, id: &str) {
        let status = self
            .xdotool(&["windowkill", id])
            .status()
            .expect("xdotool runs");
        assert!(status.success(), "xdotool windowkill {id}");
    }

    /// Waits until no visible window matches `pattern`, at most `patience`; whether it came.
    pub fn wait_until_gone(&self, pattern: &str, patience: Duration) -> bool {
        let start = Instant::now();
        while start.elapsed() < patience {
            if self.windows(pattern).is_empty() {
                return true;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        false
    }

    fn xdotool(&self, args: &[&str]) -> Command {
        let mut command = Command::new("xdotool");
        command.args(args).env("DISPLAY", &self.name);
        command
    }

    /// The processes (other than Xvfb) started with this display in their environment: the
    /// viewers of this test, found so they can be ended even when a check failed.
    fn clients(&self) -> Vec<u32> {
        let wanted = format!("DISPLAY={}", self.name);
        let Ok(entries) = std::fs::read_dir("/proc") else {
            return Vec::new();
        };
        entries
            .filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
            .filter(|&pid| pid != self.xvfb.id() && pid != std::process::id())
            .filter(|pid| {
                std::fs::read(format!("/proc/{pid}/environ"))
                    .is_ok_and(|env| env.split(|&b| b == 0).any(|var| var == wanted.as_bytes()))
            })
            .collect()
    }
}

impl Drop for Display {
    fn drop(&mut self) {
        for pid in self.clients() {
            let _ = Command::new("kill").arg(pid.to_string()).status();
        }
        let _ = self.xvfb.kill();
        let _ = self.xvfb.wait();
    }
}

/// The first executable called `name` on `PATH`.
pub fn which(name: &str) -> Option<std::path::PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(name))
        .find(|candidate| is_executable(candidate))
}

fn is_executable(path: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(path).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}
