//! viz's command line: where its view goes ([`SinkArgs`]) and how it watches a run
//! ([`LiveArgs`]). Here rather than in `viz`, so that `hil` starts viz with the same type that
//! parses viz's flags without linking rerun, which only `viz` depends on.

use std::path::PathBuf;

use crate::rt::ObserverPriority;
use bridge::Namespace;

use super::{DomainArg, namespace, positive, time_s};

/// The gRPC address a viewer started by hand (`rerun`) listens on.
pub const DEFAULT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// Where viz sends what it sees: one of `--spawn` (the default), `--connect`, `--serve-web`,
/// `--save`.
#[derive(Debug, Clone, Default, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct SinkArgs {
    /// Start a local `rerun` viewer (pip install rerun-sdk==0.36.3) and stream to it.
    #[arg(long, group = "sink")]
    pub spawn: bool,
    /// Stream to a running viewer over gRPC.
    #[arg(long, group = "sink", num_args = 0..=1, default_missing_value = DEFAULT_URL, value_name = "URL")]
    pub connect: Option<String>,
    /// Serve the web viewer on localhost (HTTP --web-port, gRPC --grpc-port).
    #[arg(long, group = "sink")]
    pub serve_web: bool,
    /// Write an .rrd recording.
    #[arg(long, group = "sink", value_name = "FILE.rrd")]
    pub save: Option<PathBuf>,
    /// --serve-web: gRPC port.
    #[arg(long, default_value_t = 9876)]
    pub grpc_port: u16,
    /// --serve-web: web viewer port.
    #[arg(long, default_value_t = 9090)]
    pub web_port: u16,
}

/// `viz` watching a run (no subcommand): what it watches, where its view goes and how it shares
/// the CPU with the loop.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct LiveArgs {
    /// Namespace of the bridge to watch.
    #[arg(long, env = bridge::env::NAMESPACE, default_value = bridge::service::DEFAULT_NAMESPACE, value_parser = namespace)]
    pub namespace: Namespace,
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub domain: DomainArg,
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub sink: SinkArgs,
    /// Display buckets per second of simulated time (each keeps the min and max of its samples).
    #[arg(long, default_value_t = 200.0, value_parser = positive)]
    pub display_hz: f64,
    /// Log every sample instead of decimating (for --save).
    #[arg(long)]
    pub full_rate: bool,
    /// Exit when the plant ends its run.
    #[arg(long)]
    pub exit_on_end: bool,
    /// Exit after this long, s.
    #[arg(long, value_parser = positive)]
    pub duration_s: Option<f64>,
    /// Flex plate stiffness for the spring-alone force k·x, N/m (Table 3).
    #[arg(long, default_value_t = 14.6e6, value_parser = positive)]
    pub spring_stiffness_n_per_m: f64,
    /// Time between two drains of the buffers, ms (each lands in the loop's idle gap, just
    /// after a tick has been answered; the 4096-sample buffer holds 0.4 s at 10 kHz).
    #[arg(long, default_value_t = 10)]
    pub poll_ms: u64,
    /// Time between two sends of the collected columns to the viewer or file, ms.
    #[arg(long, default_value_t = 500)]
    pub flush_ms: u64,
    /// CPU priority: normal (with a 0.1 ms time slice, so that its wake-ups preempt the loop's
    /// busy-polling within 0.1 ms, near the gap it aims at, and yield soon), nice (nice 19), or
    /// idle (SCHED_IDLE: it runs only when a core has nothing else to do; where the loop keeps
    /// every core busy it is starved, loses samples (counted) and still runs at random times).
    #[arg(long, value_enum, default_value_t = ObserverPriority::Normal)]
    pub priority: ObserverPriority,
    /// Pin viz to this CPU (one the loop does not use, where there is one).
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Write what the view received as JSON here.
    #[arg(long)]
    pub summary: Option<PathBuf>,
}

impl LiveArgs {
    /// viz's defaults, as an empty command line gives them.
    pub fn defaults() -> Result<Self, clap::Error> {
        super::defaults()
    }

    /// The command line that gives these values to `viz`.
    pub fn to_args(&self) -> Result<Vec<String>, super::ArgsError> {
        super::to_args(self)
    }
}

/// The name of `viz periods`' subcommand.
pub const PERIODS: &str = "periods";

/// `viz periods`: a run's period log (`periods.csv`) as a recording on simulated time, all of
/// it or a window (a failing `hil test` check's evidence).
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct PeriodsArgs {
    /// The period log (a run folder's `periods.csv`).
    #[arg(long, value_name = "FILE")]
    pub periods: PathBuf,
    /// Only the periods that end at or after this, s of simulated time.
    #[arg(long, value_parser = time_s)]
    pub from_s: Option<f64>,
    /// Only the periods that end at or before this, s.
    #[arg(long, value_parser = time_s)]
    pub to_s: Option<f64>,
    /// The flex plate's stiffness k, N/m: k·X is drawn beside the net force.
    #[arg(long, value_parser = positive)]
    pub spring_n_per_m: f64,
    /// Where the recording goes.
    #[command(flatten)]
    pub sink: SinkArgs,
}

impl PeriodsArgs {
    /// The command line that gives these values to `viz`: `periods` and its flags.
    pub fn to_args(&self) -> Result<Vec<String>, super::ArgsError> {
        super::subcommand_args(PERIODS, self)
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;
    use bridge::service::Domain;

    #[derive(Parser)]
    enum Sub {
        Periods(PeriodsArgs),
    }

    #[test]
    fn periods_args_parse_back_from_their_own_command_line() {
        let a = PeriodsArgs {
            periods: "runs/a b/periods.csv".into(),
            from_s: Some(0.1 + 0.2),
            to_s: Some(4.0),
            spring_n_per_m: 1.46e7,
            sink: SinkArgs { save: Some("evidence/x.rrd".into()), ..SinkArgs::default() },
        };
        let args = a.to_args().unwrap();
        let Sub::Periods(back) = Sub::try_parse_from(std::iter::once("viz".to_string()).chain(args.clone())).unwrap();
        assert_eq!(back, a, "{args:?}");
    }

    #[derive(Parser)]
    struct Viz {
        #[command(flatten)]
        live: LiveArgs,
    }

    /// Every field away from its default, written out (no `..`), so that a field `to_args` left
    /// out comes back as its default.
    #[test]
    fn live_args_parse_back_from_their_own_command_line_field_for_field() {
        let a = LiveArgs {
            namespace: Namespace::new("watch-1").unwrap(),
            domain: DomainArg { domain: Domain::new("remote-7").unwrap() },
            sink: SinkArgs {
                spawn: false,
                connect: None,
                serve_web: false,
                save: Some("runs/a b/recording.rrd".into()),
                grpc_port: 1,
                web_port: 2,
            },
            display_hz: 33.5,
            full_rate: true,
            exit_on_end: true,
            duration_s: Some(0.1 + 0.2),
            spring_stiffness_n_per_m: 1.25e7,
            poll_ms: 3,
            flush_ms: 40,
            priority: ObserverPriority::Idle,
            cpu: Some(1),
            summary: Some("viz.json".into()),
        };
        let args = a.to_args().unwrap();
        let back = Viz::try_parse_from(std::iter::once("viz".to_string()).chain(args.clone())).unwrap().live;
        assert_eq!(back, a, "{args:?}");
        for sink in [
            SinkArgs { spawn: true, ..SinkArgs::default() },
            SinkArgs { connect: Some(DEFAULT_URL.into()), ..SinkArgs::default() },
            SinkArgs { serve_web: true, ..SinkArgs::default() },
        ] {
            let b = LiveArgs { sink: SinkArgs { grpc_port: 9876, web_port: 9090, ..sink }, ..a.clone() };
            let args = b.to_args().unwrap();
            assert_eq!(Viz::try_parse_from(std::iter::once("viz".to_string()).chain(args)).unwrap().live, b);
        }
    }
}
