//! `hil`: the launcher of the HIL test bench. It starts the plant and the controller as separate
//! processes, collects their summaries, and lists what runs on the bridge.

use std::process::ExitCode;

use hil::cmd::{self, Cli, Command as Sub};

fn main() -> ExitCode {
    let (cli, matches): (Cli, _) = bridge_runtime::cli::parse_with_matches("hil");
    bridge::service::init_logging();
    let result = cli.domain.select().and_then(|()| match &cli.command {
        Sub::Run(args) => cmd::run::main(args, &given_on_the_command_line(&matches, cmd::RUN)),
        Sub::Stress(args) => cmd::stress::main(args),
        Sub::Experiment(args) => cmd::experiment::main(args),
        Sub::Chaos(args) => cmd::chaos::main(args),
        Sub::Margin(args) => cmd::margin::main(args),
        Sub::Relay(args) => cmd::relay::main(args),
        Sub::Test(args) => cmd::test::main(args),
        Sub::Inspect(args) => cmd::inspect::main(args),
        Sub::Replay(args) => cmd::replay::main(args),
        Sub::Doctor(args) => cmd::doctor::main(args),
        Sub::Tune(args) => cmd::tune::main(args),
        Sub::Services(args) => cmd::services::main(args),
        Sub::Schema(args) => cmd::schema::main(args),
        Sub::Pong(args) => cmd::baseline::pong(args),
        Sub::Burn(args) => cmd::baseline::burn(args),
    });
    bridge_runtime::cli::exit("hil", result)
}

/// The clap ids of the flags of subcommand `name` given on the command line (not defaults).
fn given_on_the_command_line(matches: &clap::ArgMatches, name: &str) -> Vec<String> {
    let Some(m) = matches.subcommand_matches(name) else { return Vec::new() };
    m.ids()
        .filter(|id| m.value_source(id.as_str()) == Some(clap::parser::ValueSource::CommandLine))
        .map(|id| id.as_str().to_string())
        .collect()
}
