//! The logger thread: owns the Rerun recording stream, sets the timelines, logs every frame it
//! receives, and closes the recording properly when the simulation drops its sender.
//!
//! Timelines are set here, on the thread that logs (Rerun keeps the current time per thread):
//! `step` from [`Frame::step`] and `sim_time` from [`Frame::time_s`] in seconds.
//!
//! With live controls ([`LoggerOptions::with_controls`]) the thread also waits on a second channel
//! of [`ControlRecord`]s and logs each at its own step and time, at once, even while no frame
//! comes (a paused run): events, the `controls/*` series and snapshots.
//!
//! Shutdown: when the channel closes, the thread logs a final event (frames logged and, when the
//! drop counter was passed in, frames the channel dropped), flushes with a timeout and drops the
//! stream, which is what writes the `.rrd` footer; then it reads the footer back
//! ([`check_footer`]), so a recording cut short by a failed write is reported
//! ([`LoggerReport::incomplete_recording`]), never taken for a complete one. Nothing the viewer does can stop the run: a
//! viewer that never answers or goes away only makes the flush fail, which is recorded in
//! [`LoggerReport::errors`], and the file sink beside it is unaffected.

use std::thread::JoinHandle;
use std::time::Duration;

use crossbeam_channel::{Receiver, select};
use rerun::{RecordingStream, Scalars};

use super::args::SinkPlan;
use super::channel::DroppedFrames;
use super::colouring::ChainColouring;
use super::error::ViewerError;
use super::frame::{ControlRecord, Event, EventLevel, Frame, RunInfo};
use super::layout::{self, SIM_TIME_TIMELINE, STEP_TIMELINE};
use super::recording;
use super::scene::{SceneLogger, log_event, log_statics};

/// Longest wait for the sinks to take the last data before the stream is dropped.
///
/// A gRPC client that never connected gives up after 5 s on its own; a file flushes in
/// milliseconds.
pub const FLUSH_TIMEOUT: Duration = Duration::from_secs(10);

/// Errors kept verbatim in a report; later ones are only counted.
const MAX_REPORTED_ERRORS: usize = 20;

/// What the logger thread did, returned when it ends.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LoggerReport {
    /// Frames taken from the channel.
    pub frames_received: u64,
    /// Frames fully logged to the recording (0 when headless).
    pub frames_logged: u64,
    /// Non-fatal problems (viewer not started, logging or flush failures), first ones verbatim.
    pub errors: Vec<String>,
    /// With `--save`: why the recording could not be written completely (it does not end with
    /// its footer), if it could not.
    pub incomplete_recording: Option<String>,
}

/// What the logger thread records and from where. Built with [`Self::new`], then
/// [`Self::with_drops`] and [`Self::with_controls`] as needed.
pub struct LoggerOptions {
    /// Where the recording goes.
    pub plan: SinkPlan,
    /// The static description of the run.
    pub info: RunInfo,
    /// The frames from the simulation thread; the thread records until every sender is gone.
    pub frames: Receiver<Frame>,
    /// The channel's drop count, logged as the `metrics/frames_dropped` series every frame and
    /// in the final event.
    pub dropped: Option<DroppedFrames>,
    /// The live controls' records, logged as they arrive, even while no frame comes.
    pub controls: Option<Receiver<ControlRecord>>,
}

impl LoggerOptions {
    /// Frames from `frames` recorded to `plan`, without a drop count or live controls.
    pub fn new(plan: SinkPlan, info: RunInfo, frames: Receiver<Frame>) -> Self {
        Self {
            plan,
            info,
            frames,
            dropped: None,
            controls: None,
        }
    }

    /// Also logs the channel's drop count.
    pub fn with_drops(mut self, dropped: DroppedFrames) -> Self {
        self.dropped = Some(dropped);
        self
    }

    /// Also logs the live controls' records from `controls`. The thread ends when the frame
    /// channel closes, after logging the records sent so far.
    pub fn with_controls(mut self, controls: Receiver<ControlRecord>) -> Self {
        self.controls = Some(controls);
        self
    }
}

/// Starts the logger thread. It records until the last [`FrameSender`] is dropped.
///
/// Errors (all before anything is simulated): the `.rrd` cannot be created, the stream cannot
/// start, or the thread cannot be spawned. A viewer that cannot be spawned is only a warning,
/// printed to stderr at once and kept in the report and the event log; with a headless plan the
/// thread just drains the channel.
///
/// [`FrameSender`]: super::channel::FrameSender
pub fn spawn_logger(options: LoggerOptions) -> Result<JoinHandle<LoggerReport>, ViewerError> {
    let LoggerOptions {
        plan,
        info,
        frames: rx,
        dropped,
        controls,
    } = options;
    let opened = recording::open(&plan, &info)?;
    let colouring = plan.colouring;
    for warning in &opened.warnings {
        eprintln!("coreshell-view: {warning}");
    }
    std::thread::Builder::new()
        .name("rerun-logger".to_owned())
        .spawn(move || {
            let mut errors = Errors::default();
            for warning in &opened.warnings {
                errors.push(warning.clone());
            }
            let mut report = match opened.stream {
                Some(rec) => record(
                    rec,
                    Inputs {
                        frames: &rx,
                        controls: controls.as_ref(),
                        dropped: dropped.as_ref(),
                        colouring,
                    },
                    &info,
                    &opened.warnings,
                    &mut errors,
                ),
                None => LoggerReport {
                    frames_received: rx.iter().count() as u64,
                    ..LoggerReport::default()
                },
            };
            report.errors = errors.finish();
            // The stream is gone: the file sink has written all it could, and says what failed.
            if let Some(path) = &plan.save {
                report.incomplete_recording = opened
                    .file_failure
                    .as_ref()
                    .and_then(|f| f.lock().clone())
                    .or_else(|| check_footer(path).err());
            }
            report
        })
        .map_err(ViewerError::Thread)
}

/// What the logging loop reads.
struct Inputs<'a> {
    frames: &'a Receiver<Frame>,
    controls: Option<&'a Receiver<ControlRecord>>,
    dropped: Option<&'a DroppedFrames>,
    colouring: ChainColouring,
}

/// The logging loop; returns when the frame channel closes, after the stream is flushed and
/// dropped. `warnings` (from opening the stream) go to the top of the event log.
fn record(
    rec: RecordingStream,
    inputs: Inputs<'_>,
    info: &RunInfo,
    warnings: &[String],
    errors: &mut Errors,
) -> LoggerReport {
    let Inputs {
        frames: rx,
        controls,
        dropped,
        colouring,
    } = inputs;
    if let Err(err) = log_statics(&rec, info) {
        errors.push(format!("logging the static scene: {err}"));
    }
    for warning in warnings {
        let event = Event {
            level: EventLevel::Warn,
            text: warning.clone(),
        };
        if let Err(err) = log_event(&rec, &event) {
            errors.push(format!("logging a warning: {err}"));
        }
    }

    let mut scene = SceneLogger::new(info, colouring);
    let log_control = |scene: &mut SceneLogger, record: ControlRecord, errors: &mut Errors| {
        rec.set_time_sequence(
            STEP_TIMELINE,
            i64::try_from(record.step).unwrap_or(i64::MAX),
        );
        rec.set_duration_secs(SIM_TIME_TIMELINE, record.time_s);
        if let Err(err) = scene.log_control(&rec, &record) {
            errors.push(format!(
                "logging a control record at step {}: {err}",
                record.step
            ));
        }
    };
    let never = crossbeam_channel::never();
    let mut controls_rx = controls.unwrap_or(&never);
    let mut report = LoggerReport::default();
    loop {
        let mut frame = select! {
            recv(rx) -> frame => match frame {
                Ok(frame) => frame,
                Err(_) => break,
            },
            recv(controls_rx) -> record => {
                match record {
                    Ok(record) => log_control(&mut scene, record, errors),
                    // The controls are gone; frames may still come.
                    Err(_) => controls_rx = &never,
                }
                continue;
            }
        };
        // Records sent before this frame are logged before it, each at its own time.
        for record in controls_rx.try_iter() {
            log_control(&mut scene, record, errors);
        }
        for record in std::mem::take(&mut frame.control_values) {
            log_control(&mut scene, record, errors);
        }
        report.frames_received += 1;
        rec.set_time_sequence(STEP_TIMELINE, i64::try_from(frame.step).unwrap_or(i64::MAX));
        rec.set_duration_secs(SIM_TIME_TIMELINE, frame.time_s);
        match scene.log_frame(&rec, &frame) {
            Ok(()) => report.frames_logged += 1,
            Err(err) => errors.push(format!("logging step {}: {err}", frame.step)),
        }
        if let Some(dropped) = dropped {
            let series = Scalars::single(dropped.get() as f64);
            if let Err(err) = rec.log(layout::FRAMES_DROPPED, &series) {
                errors.push(format!("logging the drop count: {err}"));
            }
        }
    }

    // Every record was sent before the frame channel closed.
    for record in controls_rx.try_iter() {
        log_control(&mut scene, record, errors);
    }
    // At the time of the last frame (or of the last record after it).
    if let Err(err) = scene.finish(&rec) {
        errors.push(format!("logging the end of the run: {err}"));
    }
    if let Err(err) = log_event(&rec, &final_event(report.frames_logged, dropped)) {
        errors.push(format!("logging the final event: {err}"));
    }
    if let Err(err) = rec.flush_with_timeout(FLUSH_TIMEOUT) {
        errors.push(format!(
            "flushing the recording (a viewer may be gone): {err}"
        ));
    }
    // The last strong handle: dropping it drops the file sink, which writes the .rrd footer.
    drop(rec);
    report
}

/// Checks that the `.rrd` at `path` ends with its footer: the stream footer at the end points
/// at the footer payload just before it, whose checksum matches. A failed write makes Rerun's
/// file writer stop before the footer, so this is what tells a complete recording from one cut
/// short (by a full disk, say), whose writer reports its error only to Rerun's own log.
pub fn check_footer(path: &std::path::Path) -> Result<(), String> {
    use rerun::external::re_log_encoding::{Decodable as _, StreamFooter};
    use std::io::{Read as _, Seek as _, SeekFrom};
    let mut file = std::fs::File::open(path).map_err(|e| format!("cannot read it back: {e}"))?;
    let len = file
        .metadata()
        .map_err(|e| format!("cannot read it back: {e}"))?
        .len();
    let footer_len = StreamFooter::ENCODED_SIZE_BYTES as u64;
    let cut_short = |what: &str| {
        let free = free_space(path).map_or(String::new(), |b| {
            format!("; {b} bytes are free on its file system")
        });
        format!("the recording could not be written completely ({what}, {len} bytes){free}")
    };
    if len < footer_len {
        return Err(cut_short("it is too short for a footer"));
    }
    let mut read_at = |offset: u64, n: usize| -> std::io::Result<Vec<u8>> {
        let mut buf = vec![0; n];
        file.seek(SeekFrom::Start(offset))?;
        file.read_exact(&mut buf)?;
        Ok(buf)
    };
    let tail = read_at(len - footer_len, footer_len as usize).map_err(|e| e.to_string())?;
    let Ok(footer) = StreamFooter::from_rrd_bytes(&tail) else {
        return Err(cut_short("it does not end with a footer"));
    };
    let Some(entry) = footer.entries.first() else {
        return Err(cut_short("its footer is empty"));
    };
    let span = entry.rrd_footer_byte_span_from_start_excluding_header;
    if span
        .start
        .checked_add(span.len)
        .and_then(|e| e.checked_add(footer_len))
        != Some(len)
    {
        return Err(cut_short("its footer does not match its length"));
    }
    let payload = read_at(span.start, span.len as usize).map_err(|e| e.to_string())?;
    if StreamFooter::compute_crc(&payload) != entry.crc_excluding_header {
        return Err(cut_short("its footer's checksum does not match"));
    }
    Ok(())
}

/// Bytes free for an unprivileged writer on the file system holding `path`.
fn free_space(path: &std::path::Path) -> Option<u64> {
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::ffi::OsStrExt as _;
        let c_path = std::ffi::CString::new(path.as_os_str().as_bytes()).ok()?;
        // SAFETY: `statvfs` is a plain C struct of integers, for which all zeros is valid.
        let mut stats: libc::statvfs = unsafe { std::mem::zeroed() };
        // SAFETY: `statvfs` reads the NUL-terminated path and writes only into `stats`.
        let rc = unsafe { libc::statvfs(c_path.as_ptr(), &mut stats) };
        #[allow(clippy::unnecessary_cast)]
        (rc == 0).then(|| (stats.f_bavail as u64).saturating_mul(stats.f_frsize as u64))
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = path;
        None
    }
}

/// The last line of the event log.
fn final_event(frames_logged: u64, dropped: Option<&DroppedFrames>) -> Event {
    match dropped.map(DroppedFrames::get) {
        Some(0) => Event {
            level: EventLevel::Info,
            text: format!("run ended: {frames_logged} frames logged, none dropped"),
        },
        Some(n) => Event {
            level: EventLevel::Warn,
            text: format!(
                "run ended: {frames_logged} frames logged, {n} dropped because the logger \
                 could not keep up (raise --frame-every to send fewer)"
            ),
        },
        None => Event {
            level: EventLevel::Info,
            text: format!("run ended: {frames_logged} frames logged"),
        },
    }
}

/// Error messages, the first [`MAX_REPORTED_ERRORS`] verbatim, the rest counted.
#[derive(Debug, Default)]
struct Errors {
    kept: Vec<String>,
    more: usize,
}

impl Errors {
    fn push(&mut self, message: String) {
        if self.kept.len() < MAX_REPORTED_ERRORS {
            self.kept.push(message);
        } else {
            self.more += 1;
        }
    }

    fn finish(mut self) -> Vec<String> {
        if self.more > 0 {
            self.kept.push(format!("... and {} more errors", self.more));
        }
        self.kept
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::viewer::channel::frame_channel;

    fn info() -> RunInfo {
        RunInfo {
            label: "unit".to_owned(),
            n_particles: 2,
            box_length_m: 1e-6,
            particle_radius_m: 1e-7,
            core_radius_m: 5e-8,
            field_direction: [0.0, 0.0, 1.0],
            parameters_text: String::new(),
            dt_s: 1e-9,
        }
    }

    #[test]
    fn headless_drains_the_channel_and_logs_nothing() {
        let (tx, rx) = frame_channel(8);
        let handle = spawn_logger(LoggerOptions::new(SinkPlan::headless(), info(), rx)).unwrap();
        for step in 0..5 {
            let frame = Frame {
                step,
                time_s: 0.0,
                positions_m: vec![[0.0; 3]; 2],
                cluster_of: vec![None; 2],
                aligned_cluster_of: Vec::new(),
                metrics: None,
                events: Vec::new(),
                control_values: Vec::new(),
            };
            while tx.try_send(frame.clone()) != crate::viewer::channel::SendOutcome::Queued {
                std::thread::yield_now();
            }
        }
        drop(tx);
        let report = handle.join().unwrap();
        assert_eq!(report.frames_received, 5);
        assert_eq!(report.frames_logged, 0);
        assert!(report.errors.is_empty(), "{:?}", report.errors);
    }

    #[test]
    fn errors_beyond_the_cap_are_counted() {
        let mut errors = Errors::default();
        for i in 0..MAX_REPORTED_ERRORS + 3 {
            errors.push(format!("e{i}"));
        }
        let list = errors.finish();
        assert_eq!(list.len(), MAX_REPORTED_ERRORS + 1);
        assert_eq!(list.last().unwrap(), "... and 3 more errors");
    }

    #[test]
    fn the_final_event_warns_only_when_frames_were_dropped() {
        let counter = DroppedFrames::default();
        assert_eq!(final_event(4, Some(&counter)).level, EventLevel::Info);
        let (tx, _rx) = frame_channel(0);
        let counter = tx.dropped_counter();
        let frame = Frame {
            step: 0,
            time_s: 0.0,
            positions_m: Vec::new(),
            cluster_of: Vec::new(),
            aligned_cluster_of: Vec::new(),
            metrics: None,
            events: Vec::new(),
            control_values: Vec::new(),
        };
        let _ = tx.try_send(frame);
        let event = final_event(4, Some(&counter));
        assert_eq!(event.level, EventLevel::Warn);
        assert!(event.text.contains("1 dropped"), "{}", event.text);
        assert_eq!(final_event(4, None).text, "run ended: 4 frames logged");
    }
}
