//! `hil tune`: lists, reads or changes the parameters of a running loop through its owners'
//! parameter services. A change names a parameter one owner has and a value in its range, or
//! nothing is sent (exit 2).

use std::time::Duration;

use anyhow::{Result, anyhow, bail};
use bridge::Namespace;
use bridge::params::{self, ParamReply, ParamRequest, Range, param_status};
use bridge_runtime::cli::{bad_input, namespace, positive};
use bridge_runtime::parameter_services::ParamClient;

/// The longest `--timeout-s`, s.
const MAX_TIMEOUT_S: f64 = 3600.0;

/// `hil tune`.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct TuneArgs {
    /// The loop's namespace (`hil run` prints it; its default is hil-<pid>).
    #[arg(long, global = true, env = bridge::env::NAMESPACE, default_value = bridge::service::DEFAULT_NAMESPACE, value_parser = namespace)]
    pub namespace: Namespace,
    /// How long to wait for the owners' replies, s (at most 3600: a change `--at-tick` far
    /// ahead is answered when its tick comes).
    #[arg(long, global = true, default_value_t = 2.0, value_parser = timeout_s)]
    pub timeout_s: f64,
    /// Print JSON instead of text: a list of parameters (`owner`, `name`, `value`, `unit`,
    /// `range`), or of changes (`owner`, `name`, `value`, `previous`, `tick`).
    #[arg(long, global = true)]
    pub json: bool,
    /// What to do.
    #[command(subcommand)]
    pub what: TuneCommand,
}

/// `hil tune list|get|set`.
#[derive(Debug, Clone, PartialEq, clap::Subcommand)]
pub enum TuneCommand {
    /// Every parameter of both ends (the controller's law, the plant's excitation): its unit,
    /// range and value.
    List,
    /// Parameters' values.
    Get {
        /// Their names.
        #[arg(required = true)]
        names: Vec<String>,
    },
    /// New values, each applied at the next tick boundary (or at `--at-tick`) and answered
    /// with the tick it took effect at. Any name unknown or value out of range: nothing changes.
    Set {
        /// `NAME=VALUE`, in the parameter's unit.
        #[arg(required = true, value_name = "NAME=VALUE", value_parser = assignment)]
        changes: Vec<(String, f64)>,
        /// Apply from this tick on (lock-step: a tuned run then repeats bit for bit).
        #[arg(long)]
        at_tick: Option<u64>,
    },
}

/// `NAME=VALUE`.
fn assignment(s: &str) -> Result<(String, f64), String> {
    let (name, value) = s.split_once('=').ok_or_else(|| format!("`{s}` is not NAME=VALUE"))?;
    let v = bridge_runtime::cli::finite(value)?;
    if name.is_empty() || name.len() > bridge::params::NAME_LEN || !name.is_ascii() {
        return Err(format!("`{name}` is not a parameter name"));
    }
    Ok((name.to_string(), v))
}

/// A positive timeout of at most [`MAX_TIMEOUT_S`].
fn timeout_s(s: &str) -> Result<f64, String> {
    let v = positive(s)?;
    if v <= MAX_TIMEOUT_S { Ok(v) } else { Err(format!("must be at most {MAX_TIMEOUT_S} s")) }
}

/// A parameter, as `--json` prints it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Parameter {
    /// Whose: `controller` or `plant`.
    pub owner: String,
    /// Its name.
    pub name: String,
    /// Its value (null: the owner's law did not say it).
    pub value: Option<f64>,
    /// Its unit.
    pub unit: String,
    /// Its range, as `(0, 1]`.
    pub range: String,
}

/// A change applied, as `--json` prints it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Change {
    /// Whose.
    pub owner: String,
    /// The parameter.
    pub name: String,
    /// Its new value.
    pub value: f64,
    /// Its value before (null: the owner did not say it).
    pub previous: Option<f64>,
    /// The first tick it applied to.
    pub tick: u64,
}

/// A parameter as its owner listed it.
struct Listed {
    owner: &'static str,
    reply: ParamReply,
}

impl Listed {
    fn name(&self) -> &str {
        params::text(&self.reply.name).unwrap_or("?")
    }

    fn parameter(&self, r: &ParamReply) -> Parameter {
        Parameter {
            owner: self.owner.to_string(),
            name: self.name().to_string(),
            value: r.value_said(),
            unit: params::text(&r.unit).unwrap_or("").to_string(),
            range: self.range_text(),
        }
    }

    /// The listed range, read from its text and ends.
    fn range(&self) -> Option<Range> {
        let r = &self.reply;
        params::text(&r.range).and_then(|t| Range::of_reply(t, r.min, r.max))
    }

    /// The listed range's text, whole where the reply's field cut it.
    fn range_text(&self) -> String {
        self.range().map_or_else(|| params::text(&self.reply.range).unwrap_or("?").to_string(), |r| r.to_string())
    }

    /// Whether `v` is within the listed range (checked as the owner will, by its [`Range`]).
    fn admits(&self, v: f64) -> bool {
        self.range().is_some_and(|r| r.contains(v))
    }
}

/// Runs it.
pub fn main(a: &TuneArgs) -> Result<()> {
    let client = ParamClient::open(&a.namespace)?;
    if client.owners().is_empty() {
        bail!(
            "nothing serves parameters in namespace {} (domain {}): is the loop running there?",
            a.namespace,
            bridge::service::domain()
        );
    }
    let timeout = Duration::from_secs_f64(a.timeout_s);
    let listed = list(&client, timeout)?;
    match &a.what {
        TuneCommand::List => {
            let all: Vec<Parameter> = listed.iter().map(|p| p.parameter(&p.reply)).collect();
            if a.json {
                return print_json(&all);
            }
            if all.is_empty() {
                println!(
                    "no parameter to tune in namespace {}: the {} lists none",
                    a.namespace,
                    client.owners().join(" and the ")
                );
            }
            for p in &all {
                println!("{:<11} {:<24} {:<12} {:<6} {}", p.owner, p.name, shown(p.value), p.unit, p.range);
            }
            Ok(())
        }
        TuneCommand::Get { names } => {
            let mut got = Vec::with_capacity(names.len());
            for n in names {
                let p = find(&listed, n)?;
                let request = ParamRequest::get(p.name());
                got.push(p.parameter(&one(&client, p, request, timeout)?));
            }
            if a.json {
                return print_json(&got);
            }
            for p in &got {
                let value = p.value.map_or_else(|| "not said".into(), |v| v.to_string());
                println!("{} = {value} {} ({})", p.name, p.unit, p.owner);
            }
            Ok(())
        }
        TuneCommand::Set { changes, at_tick } => {
            let done = set(&client, &listed, changes, *at_tick, timeout, a.json)?;
            if a.json { print_json(&done) } else { Ok(()) }
        }
    }
}

/// A value for the listing's column: as it is, or to 6 decimals when that is longer (`--json`
/// has it whole); `not said` where the owner did not say it.
fn shown(v: Option<f64>) -> String {
    let Some(v) = v else { return "not said".into() };
    let whole = v.to_string();
    if whole.len() <= 12 { whole } else { format!("{v:.6}") }
}

fn print_json<T: serde::Serialize>(v: &T) -> Result<()> {
    println!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

/// Every owner's parameters.
fn list(client: &ParamClient, timeout: Duration) -> Result<Vec<Listed>> {
    let mut out = Vec::new();
    for (owner, replies) in client.ask(ParamRequest::default(), timeout)? {
        let expected = replies.first().map_or(1, |r| r.count as usize);
        if replies.len() < expected || (replies.is_empty() && expected > 0) {
            bail!("the {owner} did not list its parameters within {timeout:?}");
        }
        out.extend(replies.into_iter().filter(|r| r.count > 0).map(|reply| Listed { owner, reply }));
    }
    Ok(out)
}

fn find<'a>(listed: &'a [Listed], name: &str) -> Result<&'a Listed> {
    listed.iter().find(|p| p.name() == name).ok_or_else(|| {
        let names: Vec<&str> = listed.iter().map(Listed::name).collect();
        let has = if names.is_empty() { "none".to_string() } else { names.join(", ") };
        bad_input(anyhow!("no parameter `{name}` in this loop (it has: {has})"))
    })
}

/// `request`'s reply from `p`'s owner.
fn one(client: &ParamClient, p: &Listed, request: ParamRequest, timeout: Duration) -> Result<ParamReply> {
    let replies = bridge_runtime::parameter_services::collect_replies(client.send_to(p.owner, request)?, timeout)?;
    let mine = replies.into_iter().next().and_then(|(_, r)| r.into_iter().next());
    mine.ok_or_else(|| anyhow!("the {} did not answer within {timeout:?}", p.owner))
}

/// Checks every change against the listing first (nothing is sent unless all are good), then
/// sends them in order, each answered with its tick.
fn set(
    client: &ParamClient,
    listed: &[Listed],
    changes: &[(String, f64)],
    at_tick: Option<u64>,
    timeout: Duration,
    quiet: bool,
) -> Result<Vec<Change>> {
    let mut checked = Vec::with_capacity(changes.len());
    for (name, value) in changes {
        let p = find(listed, name)?;
        if !p.admits(*value) {
            let range = p.range_text();
            bail!(bad_input(anyhow!("{name} = {value}: must be within {range}; nothing changed")));
        }
        checked.push((p, *value));
    }
    let mut done = Vec::with_capacity(checked.len());
    for (p, value) in checked {
        let r = one(client, p, ParamRequest::set(p.name(), value, at_tick), timeout)?;
        let name = p.name();
        match r.status {
            param_status::APPLIED => {
                if !quiet {
                    println!("{name} = {} {} from tick {} ({})", r.value, r.was(), r.tick, p.owner);
                }
                let (owner, name) = (p.owner.to_string(), name.to_string());
                done.push(Change { owner, name, value: r.value, previous: r.previous_said(), tick: r.tick });
            }
            param_status::OUT_OF_RANGE => {
                bail!(bad_input(anyhow!("{name} = {value}: refused by the {}, out of range", p.owner)))
            }
            param_status::UNKNOWN => bail!(bad_input(anyhow!("{name}: the {} no longer has it", p.owner))),
            _ => bail!(
                "{name} = {value}: refused by the {} (tick {} has passed, or too many changes wait)",
                p.owner,
                r.tick
            ),
        }
    }
    Ok(done)
}
