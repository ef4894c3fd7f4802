//! The command-line flags of the run store that the work-precision benchmark and the sweep share
//! (flattened into both argument structs, so the two commands spell and explain them alike):
//! which task of a job array runs which runs, and whether runs another build stored are reused.

use super::run_store::Shard;

/// `--shard I/N` and `--reuse-other-builds`.
#[derive(clap::Args, Debug, Clone, Default, PartialEq, Eq)]
pub struct RunStoreArgs {
    /// Run only this task's share I/N of the runs (0 <= I < N; run j is this task's when
    /// j % N = I). Each task stores its runs in --out/runs; the same command without --shard
    /// then writes the tables, figures and report from the stored runs.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Reuse stored runs made by another build of the program when their inputs (parameters,
    /// start, sample or checkpoint times) are the same; without it such runs are run again.
    #[arg(long)]
    pub reuse_other_builds: bool,
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{CommandFactory, Parser};

    /// Both commands, as the binary parses them.
    #[derive(Parser, Debug)]
    enum Commands {
        WorkPrecision(crate::bench::work_precision::WorkPrecisionArgs),
        Sweep(crate::sweep::SweepArgs),
    }

    #[test]
    fn both_commands_parse_the_same_flags_with_the_same_help() {
        let wp = Commands::try_parse_from([
            "x",
            "work-precision",
            "--shard",
            "1/3",
            "--reuse-other-builds",
        ])
        .unwrap();
        let sw = Commands::try_parse_from([
            "x",
            "sweep",
            "rst",
            "--shard",
            "1/3",
            "--reuse-other-builds",
        ])
        .unwrap();
        let expected = RunStoreArgs {
            shard: Some(Shard { index: 1, count: 3 }),
            reuse_other_builds: true,
        };
        let (Commands::WorkPrecision(wp), Commands::Sweep(sw)) = (wp, sw) else {
            panic!("parsed as the other command")
        };
        assert_eq!((&wp.store, &sw.store), (&expected, &expected));
        let help_of = |command: &str, flag: &str| {
            let mut c = Commands::command();
            let sub = c.find_subcommand_mut(command).unwrap();
            sub.get_arguments()
                .find(|a| a.get_long() == Some(flag))
                .and_then(|a| a.get_long_help().or(a.get_help()))
                .map(|h| h.to_string())
                .unwrap()
        };
        for flag in ["shard", "reuse-other-builds"] {
            assert_eq!(help_of("work-precision", flag), help_of("sweep", flag));
        }
    }
}
