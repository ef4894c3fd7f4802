//! Command-line flags that choose where the recording goes, modelled on Rerun's own CLI flags.
//!
//! | flags                          | result                                                    |
//! |--------------------------------|-----------------------------------------------------------|
//! | (none)                         | spawn the viewer if `rerun` is on `PATH` and a display is |
//! |                                | available, else headless with a one-line hint             |
//! | `--save FILE.rrd`              | write a recording file                                    |
//! | `--connect [URL]`              | stream to a running viewer over gRPC                      |
//! | `--spawn`                      | start a viewer and stream to it                           |
//! | `--save` + `--connect`/`--spawn` | both at once: the file survives a dead viewer           |
//! | `--headless`                   | record nothing                                            |
//!
//! `--frame-every SECONDS` is simulation time (s) between two frames sent to the viewer;
//! `--colour-by contact|aligned|both` (default `both`) chooses the chain colouring
//! ([`super::colouring`]).
//! [`ViewerArgs::sink_plan`] checks everything it can (save path, URL, viewer on `PATH`) before
//! anything is written, so a bad flag costs nothing.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use rerun::external::re_uri::ProxyUri;

use super::colouring::ChainColouring;
use super::error::{INSTALL_HINT, ViewerError};

/// The URL `--connect` uses when given without a value (the viewer's default gRPC port).
pub const DEFAULT_CONNECT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// Name of the viewer executable looked up on `PATH` (the same lookup `rerun::spawn` does).
pub const VIEWER_EXECUTABLE: &str = "rerun";

/// Where the recording goes and how often frames are sent.
#[derive(clap::Args, Debug, Clone, Default, PartialEq)]
pub struct ViewerArgs {
    /// Write the recording to FILE.rrd (can be combined with --connect or --spawn).
    #[arg(long, value_name = "FILE.rrd")]
    pub save: Option<PathBuf>,

    /// Stream to a running Rerun viewer over gRPC [default URL: rerun+http://127.0.0.1:9876/proxy].
    #[arg(
        long,
        value_name = "URL",
        num_args = 0..=1,
        default_missing_value = DEFAULT_CONNECT_URL,
        conflicts_with = "spawn"
    )]
    pub connect: Option<String>,

    /// Start a Rerun viewer and stream to it.
    #[arg(long)]
    pub spawn: bool,

    /// Record nothing: no viewer, no file.
    #[arg(long, conflicts_with_all = ["save", "connect", "spawn"])]
    pub headless: bool,

    /// Simulation time between two frames sent to the viewer, in seconds [default: chosen per preset].
    #[arg(long, value_name = "SECONDS", value_parser = parse_positive_seconds)]
    pub frame_every: Option<f64>,

    /// Colour particles by contact chains, by aligned chains (touching or not), or both
    /// (contact chains saturated, aligned chains without contact pale); the `a` key cycles.
    #[arg(long = "colour-by", value_enum, value_name = "MODE", default_value_t = ChainColouring::Both)]
    pub colour_by: ChainColouring,
}

/// The live half of a [`SinkPlan`]: a viewer that receives the stream as it is produced.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LiveViewer {
    /// Connect to an already running viewer at this gRPC proxy URL.
    Connect(ProxyUri),
    /// Start a viewer process (`rerun` from `PATH`) and connect to it.
    Spawn,
}

/// Resolved sinks: where the logger sends the recording.
///
/// Both `save` and `live` empty means headless: the logger drains frames and records nothing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SinkPlan {
    /// The `.rrd` file to write; its parent directory exists and its extension is `.rrd`.
    pub save: Option<PathBuf>,
    /// The live viewer, if any.
    pub live: Option<LiveViewer>,
    /// One line for the user about a choice made on their behalf (print it to stderr).
    pub notice: Option<String>,
    /// How the particles are coloured at the start.
    pub colouring: ChainColouring,
}

impl SinkPlan {
    /// A plan that records nothing.
    pub fn headless() -> Self {
        Self {
            save: None,
            live: None,
            notice: None,
            colouring: ChainColouring::default(),
        }
    }

    /// Whether nothing is recorded.
    pub fn is_headless(&self) -> bool {
        self.save.is_none() && self.live.is_none()
    }

    /// One line saying where the recording goes, e.g. for the run's banner.
    pub fn describe(&self) -> String {
        let live = match &self.live {
            Some(LiveViewer::Connect(uri)) => Some(format!("streaming to {uri}")),
            Some(LiveViewer::Spawn) => Some("streaming to a spawned viewer".to_owned()),
            None => None,
        };
        let save = self
            .save
            .as_ref()
            .map(|path| format!("saving to {}", path.display()));
        match (save, live) {
            (Some(save), Some(live)) => format!("{save} and {live}"),
            (Some(one), None) | (None, Some(one)) => one,
            (None, None) => "headless: nothing is recorded".to_owned(),
        }
    }
}

impl ViewerArgs {
    /// Resolves the flags into sinks, validating them before anything is written.
    ///
    /// With no sink flag this spawns the viewer when a `rerun` executable is on `PATH` (and,
    /// on Linux, a display is set), and otherwise runs headless with a [`SinkPlan::notice`]
    /// saying why and what to do.
    pub fn sink_plan(&self) -> Result<SinkPlan, ViewerError> {
        let path = std::env::var_os("PATH");
        self.plan_on(&Host {
            path: path.as_deref(),
            has_display: has_display(),
        })
    }

    /// [`Self::sink_plan`] on a given host (for tests).
    fn plan_on(&self, host: &Host<'_>) -> Result<SinkPlan, ViewerError> {
        let any_sink = self.save.is_some() || self.connect.is_some() || self.spawn;
        if self.headless {
            if any_sink {
                return Err(ViewerError::ConflictingFlags(
                    "--headless cannot be combined with --save, --connect or --spawn".to_owned(),
                ));
            }
            return Ok(SinkPlan {
                colouring: self.colour_by,
                ..SinkPlan::headless()
            });
        }
        if self.spawn && self.connect.is_some() {
            return Err(ViewerError::ConflictingFlags(
                "--spawn and --connect both choose the live viewer; give only one".to_owned(),
            ));
        }

        let save = self.save.as_deref().map(validate_save_path).transpose()?;
        let viewer_on_path = || {
            host.path
                .and_then(|p| find_executable(VIEWER_EXECUTABLE, p))
        };

        let (live, notice) = if let Some(url) = &self.connect {
            (Some(LiveViewer::Connect(parse_connect_url(url)?)), None)
        } else if self.spawn {
            if viewer_on_path().is_none() {
                return Err(ViewerError::ViewerNotFound);
            }
            (Some(LiveViewer::Spawn), None)
        } else if save.is_some() {
            (None, None)
        } else if viewer_on_path().is_some() && host.has_display {
            let notice = "no --save/--connect/--spawn given: spawning the Rerun viewer \
                          (--headless records nothing)";
            (Some(LiveViewer::Spawn), Some(notice.to_owned()))
        } else if viewer_on_path().is_some() {
            let notice = "no display for the Rerun viewer, running headless; \
                          use --save FILE.rrd to record the run";
            (None, Some(notice.to_owned()))
        } else {
            let notice = format!("no Rerun viewer on PATH, running headless; {INSTALL_HINT}");
            (None, Some(notice))
        };
        Ok(SinkPlan {
            save,
            live,
            notice,
            colouring: self.colour_by,
        })
    }
}

/// What the auto-spawn decision looks at.
struct Host<'a> {
    /// The `PATH` value.
    path: Option<&'a OsStr>,
    /// Whether a viewer window can open.
    has_display: bool,
}

/// Whether a window can open: on Linux and the BSDs only with an X11 or Wayland display.
fn has_display() -> bool {
    if cfg!(any(target_os = "macos", target_os = "windows")) {
        return true;
    }
    ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|var| std::env::var_os(var).is_some_and(|v| !v.is_empty()))
}

/// Checks that `path` can become a recording: extension `.rrd`, then the checks of
/// [`crate::output::preflight::check_one`] (not a directory, its directory present and writable).
/// Nothing is created or truncated.
fn validate_save_path(path: &Path) -> Result<PathBuf, ViewerError> {
    let fail = |reason: &str| ViewerError::SavePath {
        path: path.to_owned(),
        reason: reason.to_owned(),
    };
    let is_rrd = path
        .extension()
        .is_some_and(|ext| ext.eq_ignore_ascii_case("rrd"));
    if !is_rrd {
        return Err(fail("the file name must end in .rrd"));
    }
    let output = crate::output::preflight::Output {
        flag: "--save",
        path,
        kind: crate::output::preflight::OutputKind::File,
    };
    if let Err(e) = crate::output::preflight::check_one(&output) {
        let reason = crate::presets::InputError::from(e).message;
        return Err(fail(&reason));
    }
    Ok(path.to_owned())
}

/// Parses a `--connect` value as a Rerun gRPC proxy URL.
fn parse_connect_url(url: &str) -> Result<ProxyUri, ViewerError> {
    url.parse::<ProxyUri>()
        .map_err(|err| ViewerError::ConnectUrl {
            url: url.to_owned(),
            reason: err.to_string(),
        })
}

/// The first executable file called `name` in the directories of `path_var` (a `PATH` value).
pub(crate) fn find_executable(name: &str, path_var: &OsStr) -> Option<PathBuf> {
    std::env::split_paths(path_var)
        .map(|dir| dir.join(name))
        .find(|candidate| is_executable(candidate))
}

#[cfg(unix)]
fn is_executable(path: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt as _;
    path.metadata()
        .is_ok_and(|meta| meta.is_file() && meta.permissions().mode() & 0o111 != 0)
}

#[cfg(not(unix))]
fn is_executable(path: &Path) -> bool {
    path.is_file() || path.with_extension("exe").is_file()
}

/// Clap value parser for `--frame-every`: a finite number of seconds greater than zero.
fn parse_positive_seconds(text: &str) -> Result<f64, String> {
    let seconds: f64 = text
        .parse()
        .map_err(|_| format!("{text:?} is not a number of seconds"))?;
    if seconds.is_finite() && seconds > 0.0 {
        Ok(seconds)
    } else {
        Err(format!("{text:?} must be a positive number of seconds"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use std::ffi::OsString;

    /// A host with a display and this `PATH`.
    fn host(path: Option<&OsStr>) -> Host<'_> {
        Host {
            path,
            has_display: true,
        }
    }

    /// A `PATH` value made of the given directories.
    fn path_of(dirs: &[&Path]) -> OsString {
        std::env::join_paths(dirs).expect("test directories contain no path separator")
    }

    #[derive(Parser, Debug)]
    struct Cli {
        #[command(flatten)]
        viewer: ViewerArgs,
    }

    fn parse(args: &[&str]) -> Result<ViewerArgs, clap::Error> {
        let argv = std::iter::once("coreshell-view").chain(args.iter().copied());
        Cli::try_parse_from(argv).map(|cli| cli.viewer)
    }

    /// A directory holding an executable `rerun` script, and one without.
    fn fake_paths() -> (tempfile::TempDir, OsString, OsString) {
        let dir = tempfile::tempdir().unwrap();
        let bin = dir.path().join("bin");
        let empty = dir.path().join("empty");
        std::fs::create_dir_all(&bin).unwrap();
        std::fs::create_dir_all(&empty).unwrap();
        let rerun = bin.join(VIEWER_EXECUTABLE);
        std::fs::write(&rerun, "#!/bin/sh\n").unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt as _;
            std::fs::set_permissions(&rerun, std::fs::Permissions::from_mode(0o755)).unwrap();
        }
        let with = path_of(&[&empty, &bin]);
        let without = path_of(&[&empty]);
        (dir, with, without)
    }

    #[test]
    fn connect_without_value_uses_the_default_url() {
        let args = parse(&["--connect"]).unwrap();
        assert_eq!(args.connect.as_deref(), Some(DEFAULT_CONNECT_URL));
        let plan = args.plan_on(&host(None)).unwrap();
        let expected = DEFAULT_CONNECT_URL.parse::<ProxyUri>().unwrap();
        assert_eq!(plan.live, Some(LiveViewer::Connect(expected)));
        assert_eq!(plan.save, None);
    }

    #[test]
    fn connect_with_value_and_save_gives_both_sinks() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("run.rrd");
        let file_arg = file.to_str().unwrap();
        let url = "rerun+http://127.0.0.1:9999/proxy";
        let args = parse(&["--connect", url, "--save", file_arg]).unwrap();
        let plan = args.plan_on(&host(None)).unwrap();
        assert_eq!(plan.save.as_deref(), Some(file.as_path()));
        assert_eq!(plan.live, Some(LiveViewer::Connect(url.parse().unwrap())));
        assert!(!file.exists(), "validation must not create the file");
    }

    #[test]
    fn connect_rejects_a_url_that_is_not_a_proxy() {
        let args = parse(&["--connect", "http://example.com/not-rerun"]).unwrap();
        let err = args.plan_on(&host(None)).unwrap_err();
        assert!(matches!(err, ViewerError::ConnectUrl { .. }), "{err}");
    }

    #[test]
    fn headless_conflicts_with_every_sink_flag() {
        for flag in [&["--save", "x.rrd"][..], &["--connect"], &["--spawn"]] {
            let mut args = vec!["--headless"];
            args.extend_from_slice(flag);
            assert!(parse(&args).is_err(), "--headless {flag:?} must be refused");
        }
        assert!(parse(&["--spawn", "--connect"]).is_err());
        let manual = ViewerArgs {
            headless: true,
            spawn: true,
            ..ViewerArgs::default()
        };
        assert!(matches!(
            manual.plan_on(&host(None)),
            Err(ViewerError::ConflictingFlags(_))
        ));
    }

    #[test]
    fn headless_records_nothing() {
        let plan = parse(&["--headless"]).unwrap().sink_plan().unwrap();
        assert!(plan.is_headless());
        assert_eq!(plan.notice, None);
    }

    #[test]
    fn no_flag_spawns_when_rerun_is_on_path_else_runs_headless_with_a_hint() {
        let (_dir, with, without) = fake_paths();
        let args = parse(&[]).unwrap();

        let plan = args.plan_on(&host(Some(&with))).unwrap();
        assert_eq!(plan.live, Some(LiveViewer::Spawn));
        assert!(plan.notice.is_some());

        let plan = args.plan_on(&host(Some(&without))).unwrap();
        assert!(plan.is_headless());
        let notice = plan.notice.unwrap();
        assert!(notice.contains("pip install rerun-sdk==0.36.3"), "{notice}");
        assert!(!notice.contains('\n'), "the hint is one line: {notice}");
    }

    #[test]
    fn no_flag_without_a_display_runs_headless_and_says_how_to_record() {
        let (_dir, with, _without) = fake_paths();
        let no_display = Host {
            path: Some(&with),
            has_display: false,
        };
        let plan = parse(&[]).unwrap().plan_on(&no_display).unwrap();
        assert!(plan.is_headless());
        assert!(plan.notice.unwrap().contains("--save FILE.rrd"));
        // An explicit --spawn is the user's call.
        let plan = parse(&["--spawn"]).unwrap().plan_on(&no_display).unwrap();
        assert_eq!(plan.live, Some(LiveViewer::Spawn));
    }

    #[test]
    fn explicit_spawn_without_a_viewer_is_an_error() {
        let (_dir, with, without) = fake_paths();
        let args = parse(&["--spawn"]).unwrap();
        assert_eq!(
            args.plan_on(&host(Some(&with))).unwrap().live,
            Some(LiveViewer::Spawn)
        );
        let err = args.plan_on(&host(Some(&without))).unwrap_err();
        assert!(matches!(err, ViewerError::ViewerNotFound));
        assert!(err.to_string().contains("pip install rerun-sdk==0.36.3"));
    }

    #[test]
    fn save_alone_does_not_spawn() {
        let (dir, with, _without) = fake_paths();
        let file = dir.path().join("out.rrd");
        let args = parse(&["--save", file.to_str().unwrap()]).unwrap();
        let plan = args.plan_on(&host(Some(&with))).unwrap();
        assert_eq!(plan.live, None);
        assert_eq!(plan.save, Some(file));
    }

    #[test]
    fn save_path_errors_name_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let cases = [
            (dir.path().join("missing/run.rrd"), "does not exist"),
            (dir.path().join("run.txt"), ".rrd"),
            (dir.path().join("run"), ".rrd"),
        ];
        for (path, reason) in cases {
            let args = ViewerArgs {
                save: Some(path.clone()),
                ..ViewerArgs::default()
            };
            let err = args.plan_on(&host(None)).unwrap_err();
            let text = err.to_string();
            assert!(matches!(err, ViewerError::SavePath { .. }), "{text}");
            assert!(text.contains(&path.display().to_string()), "{text}");
            assert!(text.contains(reason), "{text}");
        }
        let a_dir = dir.path().join("d.rrd");
        std::fs::create_dir(&a_dir).unwrap();
        let args = ViewerArgs {
            save: Some(a_dir),
            ..ViewerArgs::default()
        };
        assert!(args.plan_on(&host(None)).is_err());
    }

    #[test]
    fn a_bare_file_name_saves_in_the_current_directory() {
        assert_eq!(
            validate_save_path(Path::new("run.RRD")).unwrap(),
            PathBuf::from("run.RRD")
        );
    }

    #[test]
    fn frame_every_must_be_positive_seconds() {
        assert_eq!(
            parse(&["--frame-every", "0.25"]).unwrap().frame_every,
            Some(0.25)
        );
        assert_eq!(parse(&[]).unwrap().frame_every, None);
        for bad in ["0", "-1", "inf", "NaN", "soon"] {
            assert!(parse(&["--frame-every", bad]).is_err(), "{bad}");
        }
    }

    #[test]
    fn colour_by_defaults_to_both_and_reaches_the_plan() {
        assert_eq!(parse(&[]).unwrap().colour_by, ChainColouring::Both);
        let args = parse(&["--colour-by", "aligned", "--headless"]).unwrap();
        assert_eq!(args.sink_plan().unwrap().colouring, ChainColouring::Aligned);
        assert!(parse(&["--colour-by", "rainbow"]).is_err());
    }

    #[test]
    fn describe_names_both_sinks() {
        let plan = SinkPlan {
            save: Some(PathBuf::from("run.rrd")),
            live: Some(LiveViewer::Spawn),
            notice: None,
            colouring: ChainColouring::Both,
        };
        assert_eq!(
            plan.describe(),
            "saving to run.rrd and streaming to a spawned viewer"
        );
        assert_eq!(
            SinkPlan::headless().describe(),
            "headless: nothing is recorded"
        );
    }
}
