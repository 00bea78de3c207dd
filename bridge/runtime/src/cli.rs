//! The command-line vocabulary every binary shares: the loop flags, the parsers of numbers and
//! names, one-line errors and one exit-status policy. It sits behind the `cli` feature, so that a
//! program that only embeds the contract does not pull in clap and anyhow.
//!
//! Exit statuses, in every binary: 0 for a clean stop (also on SIGINT or SIGTERM), 1 for a
//! failure at run time, 2 for bad input (a flag, a value outside its set, a parameter file).

use std::process::ExitCode;

mod to_args;
mod values;
pub mod viz;

pub use to_args::{ArgsError, subcommand_args, to_args};
pub use values::{
    MAX_VALUES, Values, excitation_values, fraction_or_zero_values, non_negative_values, positive_values,
};

use crate::rt::RtOptions;
use bridge::env;
use bridge::pacing::{DEFAULT_SPIN_MARGIN_NS, WaitMode};
use bridge::params::Range;
use bridge::service::{DEFAULT_NAMESPACE, Domain, Namespace};

/// The subcommand of a loop process (`plant`, `controller`) that runs the loop.
pub const RUN: &str = "run";

/// The `--domain` flag of every binary that opens the bridge's services, defined once.
#[derive(Debug, Clone, Default, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct DomainArg {
    /// iceoryx2 domain (its file prefix): processes of different domains share nothing, as on
    /// two hosts; a relay joins them (`hil relay`). Empty: iceoryx2's default.
    #[arg(long, global = true, env = env::DOMAIN, default_value = "", hide_default_value = true, value_parser = domain)]
    pub domain: Domain,
}

impl DomainArg {
    /// Makes it the process's domain (before anything is opened).
    pub fn select(&self) -> anyhow::Result<()> {
        bridge::service::select_domain(&self.domain).map_err(bad_input)
    }
}

/// Parses a domain name.
pub fn domain(s: &str) -> Result<Domain, String> {
    Domain::new(s).map_err(|e| e.to_string())
}

/// The flags of every loop process (`plant run`, `controller run`), defined once.
#[derive(Debug, Clone, PartialEq, clap::Args, serde::Serialize, serde::Deserialize)]
pub struct LoopArgs {
    #[command(flatten)]
    #[serde(flatten)]
    #[allow(missing_docs)]
    pub domain: DomainArg,
    /// Namespace of the services (runs with different namespaces coexist).
    #[arg(long, env = env::NAMESPACE, default_value = DEFAULT_NAMESPACE, value_parser = namespace)]
    pub namespace: Namespace,
    /// How to wait: spin (busy-poll), block (events and sleeps), hybrid (sleep, then spin).
    #[arg(long, value_enum, env = env::WAIT, default_value_t = WaitMode::Spin)]
    pub wait: WaitMode,
    /// hybrid: stop sleeping this long before the deadline, µs.
    #[arg(long, default_value_t = DEFAULT_SPIN_MARGIN_NS as f64 * 1e-3, value_parser = non_negative)]
    pub spin_margin_us: f64,
    /// Pin the process to this CPU.
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Run under SCHED_FIFO at this priority (1-99), if permitted.
    #[arg(long, value_parser = clap::value_parser!(i32).range(1..=99))]
    pub rt_priority: Option<i32>,
    /// Lock the process's memory (mlockall), if permitted.
    #[arg(long)]
    pub mlock: bool,
}

impl LoopArgs {
    /// hybrid's spin margin, ns.
    pub fn spin_margin_ns(&self) -> u64 {
        (self.spin_margin_us * 1e3) as u64
    }

    /// The real-time set-up asked for.
    pub fn rt_options(&self) -> RtOptions {
        RtOptions { cpu: self.cpu, rt_priority: self.rt_priority, lock_memory: self.mlock }
    }
}

/// The value of a clap `Args` type that an empty command line gives: its defaults, from its one
/// definition (and, for flags read from the environment, from this process's environment).
pub fn defaults<T: clap::Args + clap::FromArgMatches>() -> Result<T, clap::Error> {
    let matches = T::augment_args(clap::Command::new("defaults")).try_get_matches_from(["defaults"])?;
    T::from_arg_matches(&matches)
}

/// The value of a clap `Args` type that the command line of its subcommand `name` gives (`name`
/// first, no program name): the way back from [`subcommand_args`].
pub fn parse_subcommand_args<T: clap::Args + clap::FromArgMatches>(
    name: &'static str,
    args: &[String],
) -> Result<T, clap::Error> {
    let command = clap::Command::new("args").subcommand(T::augment_args(clap::Command::new(name)));
    let matches = command.try_get_matches_from(std::iter::once("args").chain(args.iter().map(String::as_str)))?;
    match matches.subcommand() {
        Some((given, m)) if given == name => T::from_arg_matches(m),
        _ => Err(clap::Error::new(clap::error::ErrorKind::MissingSubcommand)),
    }
}

/// Parses a namespace.
pub fn namespace(s: &str) -> Result<Namespace, String> {
    Namespace::new(s).map_err(|e| e.to_string())
}

fn number(s: &str) -> Result<f64, String> {
    s.trim().parse::<f64>().map_err(|_| format!("`{s}` is not a number"))
}

/// A finite number.
pub fn finite(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v.is_finite() { Ok(v) } else { Err("must be finite".into()) }
}

/// A positive, finite number.
pub fn positive(s: &str) -> Result<f64, String> {
    Range::Positive.check(number(s)?)
}

/// Zero or a positive, finite number.
pub fn non_negative(s: &str) -> Result<f64, String> {
    Range::NonNegative.check(number(s)?)
}

/// A number within (0, 1].
pub fn fraction(s: &str) -> Result<f64, String> {
    Range::Fraction.check(number(s)?)
}

/// A number within [0, 1].
pub fn fraction_or_zero(s: &str) -> Result<f64, String> {
    Range::FractionOrZero.check(number(s)?)
}

/// The longest run any flag may ask for, s (about 116 days).
pub const MAX_RUN_S: f64 = 1e7;

/// A positive time of a run, at most [`MAX_RUN_S`].
pub fn duration_s(s: &str) -> Result<f64, String> {
    let v = positive(s)?;
    if v <= MAX_RUN_S { Ok(v) } else { Err(format!("must be at most {MAX_RUN_S} s")) }
}

/// A time of a run where 0 means "until stopped", at most [`MAX_RUN_S`].
pub fn run_time_s(s: &str) -> Result<f64, String> {
    let v = non_negative(s)?;
    if v <= MAX_RUN_S { Ok(v) } else { Err(format!("must be at most {MAX_RUN_S} s")) }
}

/// A time within a run, s: zero up to [`MAX_RUN_S`] (a settling time, an event's time, a
/// timeout where 0 means none).
pub fn time_s(s: &str) -> Result<f64, String> {
    run_time_s(s)
}

/// The excitation frequencies any flag may ask for, Hz: a period of at most 1000 s, and below
/// half the fastest tick rate.
pub const EXCITATION_HZ: std::ops::RangeInclusive<f64> = 1e-3..=5e4;

/// An excitation frequency within [`EXCITATION_HZ`].
pub fn excitation_hz(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if EXCITATION_HZ.contains(&v) { Ok(v) } else { Err("must be within 0.001..=50000 Hz".into()) }
}

/// The tick rates the plant keeps, Hz.
pub const TICK_RATES_HZ: std::ops::RangeInclusive<f64> = 1_000.0..=100_000.0;

/// A tick rate within [`TICK_RATES_HZ`].
pub fn tick_rate_hz(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if TICK_RATES_HZ.contains(&v) { Ok(v) } else { Err("must be within 1000..=100000 Hz".into()) }
}

/// Bad input (a flag, a file the user named, a value out of range): exit status 2.
#[derive(Debug)]
pub struct BadInput(anyhow::Error);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:#}", self.0)
    }
}

impl std::error::Error for BadInput {}

/// Marks an error as bad input (exit status 2); every other error is a failure at run time (1).
pub fn bad_input(error: impl Into<anyhow::Error>) -> anyhow::Error {
    anyhow::Error::new(BadInput(error.into()))
}

/// The exit status of a binary's result, its error printed on one line as `<bin>: error: ...`.
pub fn exit(bin: &str, result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{bin}: error: {e:#}");
            ExitCode::from(status(&e))
        }
    }
}

/// The exit status of an error: 2 for bad input ([`BadInput`] anywhere in its chain), else 1.
pub fn status(e: &anyhow::Error) -> u8 {
    if e.chain().any(|c| c.is::<BadInput>()) { 2 } else { 1 }
}

/// Parses the command line; a mistake in it is one line on stderr and exit status 2 (help and
/// version print as clap prints them).
pub fn parse<T: clap::Parser>(bin: &str) -> T {
    parse_with_matches(bin).0
}

/// [`parse`], with clap's matches beside the value (which flags were given on the command line).
pub fn parse_with_matches<T: clap::Parser>(bin: &str) -> (T, clap::ArgMatches) {
    use clap::error::ErrorKind;
    let parsed = T::command().try_get_matches().and_then(|m| T::from_arg_matches(&m).map(|t| (t, m)));
    match parsed {
        Ok(t) => t,
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => e.exit(),
        Err(e) if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            eprintln!("{}", missing_subcommand::<T>(bin, std::env::args().skip(1)));
            std::process::exit(2)
        }
        Err(e) => {
            eprintln!("{bin}: error: {}", one_line(&e.render().to_string()));
            std::process::exit(2)
        }
    }
}

/// The one-line error for a command line that stops short of a subcommand (`hil`, `hil tune`):
/// which subcommands there are, and where the help is.
fn missing_subcommand<T: clap::CommandFactory>(bin: &str, args: impl Iterator<Item = String>) -> String {
    let (mut cmd, mut path) = (T::command(), vec![bin.to_string()]);
    for a in args {
        let Some(sub) = cmd.find_subcommand(&a).cloned() else { continue };
        (cmd, path) = (sub, [path, vec![a]].concat());
    }
    let names: Vec<&str> = cmd.get_subcommands().filter(|c| !c.is_hide_set()).map(|c| c.get_name()).collect();
    let path = path.join(" ");
    if names.is_empty() {
        return format!("{path}: error: arguments are needed; `{path} --help` says which");
    }
    format!("{path}: error: a subcommand is needed, one of: {}; `{path} --help` says what each does", names.join(", "))
}

/// clap's error text without its usage block, tips and blank lines, on one line.
pub fn one_line(text: &str) -> String {
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.starts_with("tip:"))
        .map(|l| l.strip_prefix("error: ").unwrap_or(l))
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_subcommand_is_one_line_naming_the_choices_at_its_level() {
        #[derive(clap::Parser)]
        #[command(arg_required_else_help = true)]
        struct Top {
            #[command(subcommand)]
            sub: Sub,
        }
        #[derive(clap::Subcommand)]
        enum Sub {
            Run,
            #[command(arg_required_else_help = true)]
            Tune {
                #[command(subcommand)]
                sub: TuneSub,
            },
            #[command(hide = true)]
            Pong,
        }
        #[derive(clap::Subcommand)]
        enum TuneSub {
            Get,
            Set,
        }
        let line = |args: &[&str]| missing_subcommand::<Top>("hil", args.iter().map(|a| a.to_string()));
        assert_eq!(
            line(&[]),
            "hil: error: a subcommand is needed, one of: run, tune; `hil --help` says what each does"
        );
        let tune = "hil tune: error: a subcommand is needed, one of: get, set; `hil tune --help` says what each does";
        assert_eq!(line(&["--domain", "d", "tune"]), tune);
    }

    #[test]
    fn clap_errors_fold_into_one_line() {
        let text = "error: invalid value 'x' for '--wait <WAIT>'\n  [possible values: spin, block, hybrid]\n\nFor more information, try '--help'.\n";
        assert_eq!(one_line(text), "invalid value 'x' for '--wait <WAIT>' [possible values: spin, block, hybrid]");
        let unknown = "error: unexpected argument '--foo' found\n\n  tip: to pass '--foo' as a value, use '-- --foo'\n\nUsage: plant run [OPTIONS]\n\nFor more information, try '--help'.\n";
        assert_eq!(one_line(unknown), "unexpected argument '--foo' found");
    }

    #[test]
    fn numbers_outside_their_set_are_refused() {
        assert!(finite("nan").is_err() && finite("1e400").is_err() && finite("-2").is_ok());
        assert!(positive("0").is_err() && positive("1e-9").is_ok());
        assert!(non_negative("-1").is_err() && non_negative("0").is_ok());
        assert!(fraction("0").is_err() && fraction("1").is_ok() && fraction("1.5").is_err());
        assert!(tick_rate_hz("999").is_err() && tick_rate_hz("nan").is_err() && tick_rate_hz("1e5").is_ok());
        assert!(number("abc").is_err());
        assert!(duration_s("1e20").is_err() && duration_s("0").is_err() && duration_s("3").is_ok());
        assert!(run_time_s("1e20").is_err() && run_time_s("0").is_ok());
    }

    #[test]
    fn bad_input_is_status_2_and_anything_else_1() {
        assert_eq!(exit("t", Ok(())), ExitCode::SUCCESS);
        let bad = bad_input(anyhow::anyhow!("--x must be positive")).context("reading flags");
        assert_eq!(exit("t", Err(bad)), ExitCode::from(2));
        assert_eq!(exit("t", Err(anyhow::anyhow!("the plant failed"))), ExitCode::from(1));
    }
}
