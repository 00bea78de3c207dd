//! What the README says, the bench does (issue #27): the flags every binary's `--help` lists
//! and the README's are the same set; the README's synopsis lines parse as written; a file that
//! is not there is one line of error and exit status 2 in every binary that reads one; the
//! `--controller-cmd` help names every variable hil hands the command; a file it shows is whole.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

use clap::Parser;
use common::*;

/// The workspace's binaries, whose flags the README documents.
const BINARIES: [&str; 4] = ["plant", "controller", "viz", "hil"];

/// Flags the README names that are other tools' (cargo, cmake, pip, python, pytest and its
/// plugin, the rerun viewer, openssl, the manuals' block runner), each with the tool.
const OTHER_TOOLS: [(&str, &str); 26] = [
    ("--release", "cargo"),
    ("--test", "cargo"),
    ("--lib", "cargo"),
    ("--profile", "cargo"),
    ("--bins", "cargo"),
    ("--examples", "cargo"),
    ("--workspace", "cargo"),
    ("--locked", "cargo"),
    ("--package", "cargo"),
    ("--build", "cmake"),
    ("--install", "cmake"),
    ("--prefix", "cmake"),
    ("--port", "rerun"),
    ("--web-viewer-port", "rerun"),
    ("--bind", "rerun"),
    ("--hil-scenarios", "pytest (resonant_eha's plugin)"),
    ("--junitxml", "pytest"),
    ("--cflags", "pkg-config"),
    ("--libs", "pkg-config"),
    ("--help", "clap, in every binary and the C runner (not listed in its own help)"),
    // The pytest plugin's options (controller/python/README.md).
    ("--hil", "the pytest plugin: its options' prefix (`--hil-*`)"),
    ("--hil-controller-cmd", "the pytest plugin"),
    ("--hil-controller-fmu", "the pytest plugin"),
    ("--hil-out", "the pytest plugin"),
    ("--hil-realtime", "the pytest plugin"),
    ("--debug", ".ci/readme-blocks"),
];

/// The manuals: the top README and each crate folder's, as the top README's map lists them.
const MANUALS: [&str; 7] = [
    "README.md",
    "bridge/README.md",
    "plant/README.md",
    "controller/README.md",
    "controller/python/README.md",
    "viz/README.md",
    "tests/README.md",
];

/// The manuals' text, one after the other.
fn readme() -> String {
    MANUALS.iter().map(|m| std::fs::read_to_string(format!("{}/../{m}", env!("CARGO_MANIFEST_DIR"))).unwrap()).collect()
}

/// The top README is a map (at most 400 lines) that names every manual, and every crate folder
/// has its own (issue #37).
#[test]
fn the_top_readme_is_a_map_of_the_manuals_and_each_crate_has_one() {
    let top = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap();
    assert!(top.lines().count() <= 400, "README.md has {} lines", top.lines().count());
    for manual in &MANUALS[1..] {
        assert!(top.contains(&format!("`{manual}`")), "README.md does not name {manual}");
    }
    for folder in ["bridge", "plant", "controller", "viz", "tests"] {
        let manual = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(folder).join("README.md");
        assert!(manual.is_file(), "{folder}/ has no README.md");
    }
}

/// `bin path... --help`, its text.
fn help(bin: &str, path: &[&str]) -> String {
    let out = Command::new(common::bin(bin)).args(path).arg("--help").output().unwrap();
    assert!(out.status.success(), "{bin} {path:?} --help: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// The long flags a help text defines (its option lines, not the flags its prose mentions) and
/// its subcommands.
fn defined(help: &str) -> (Vec<String>, Vec<String>) {
    let (mut flags, mut commands, mut in_commands) = (Vec::new(), Vec::new(), false);
    for line in help.lines() {
        let t = line.trim_start();
        // An old spelling kept as an alias counts as defined (`[aliases: --torque-nm]`).
        if let Some((_, aliases)) = t.split_once("[aliases: ").or_else(|| t.split_once("[alias: ")) {
            flags.extend(aliases.trim_end_matches(']').split(", ").filter(|a| a.starts_with("--")).map(String::from));
        }
        if line.ends_with(':') && !line.starts_with(' ') {
            in_commands = line == "Commands:";
            continue;
        }
        if in_commands && line.starts_with("  ") && !line.starts_with("   ") {
            let name = t.split_whitespace().next().unwrap_or_default();
            if name != "help" && !name.is_empty() {
                commands.push(name.to_string());
            }
        } else if t.starts_with('-') && line.len() - t.len() <= 6 {
            // An option line (`  -h, --help`, `      --flag <VALUE>`), not its description.
            if let Some(flag) = t.split([' ', ',', '=', '[', '<']).find(|w| w.starts_with("--")) {
                flags.push(flag.to_string());
            }
        }
    }
    (flags, commands)
}

/// Every long flag of a binary and its subcommands, with where it is defined.
fn flags_of(bin: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut todo = vec![Vec::<String>::new()];
    while let Some(path) = todo.pop() {
        let args: Vec<&str> = path.iter().map(String::as_str).collect();
        let (flags, commands) = defined(&help(bin, &args));
        for f in flags.into_iter().filter(|f| f != "--help" && f != "--version") {
            out.entry(f).or_insert_with(|| format!("{bin} {}", path.join(" ")));
        }
        for c in commands {
            todo.push(path.iter().cloned().chain([c]).collect());
        }
    }
    out
}

/// The long flags a text names.
fn named_in(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (i, _) in text.match_indices("--") {
        let before = text[..i].chars().next_back();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '-') {
            continue;
        }
        let name: String = text[i + 2..].chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '-').collect();
        if name.len() > 1 && name.starts_with(|c: char| c.is_ascii_lowercase()) {
            out.insert(format!("--{}", name.trim_end_matches('-')));
        }
    }
    out
}

#[test]
fn every_flag_in_a_binarys_help_is_in_the_readme_and_every_flag_in_the_readme_is_a_binarys() {
    let text = readme();
    let named = named_in(&text);
    let mut ours = BTreeSet::new();
    let mut undocumented = Vec::new();
    for bin in BINARIES {
        for (flag, place) in flags_of(bin) {
            if !named.contains(&flag) {
                undocumented.push(format!("{flag} ({place})"));
            }
            ours.insert(flag);
        }
    }
    let other: BTreeSet<&str> = OTHER_TOOLS.iter().map(|(f, _)| *f).collect();
    let unknown: Vec<&String> = named.iter().filter(|f| !ours.contains(*f) && !other.contains(f.as_str())).collect();
    assert!(
        undocumented.is_empty() && unknown.is_empty(),
        "flags in --help that the README never names: {undocumented:?}; flags the README names that no binary has: {unknown:?}"
    );
}

#[test]
fn the_readmes_hil_synopsis_lines_parse_as_written() {
    let text = readme();
    let start = text.find("## hil: run, experiments, stress, chaos, margin").unwrap();
    let block = &text[start..];
    let block = &block[block.find("```text").unwrap() + 7..];
    let block = &block[..block.find("```").unwrap()];
    // The lines that are commands as they stand (no [optional] parts, alternatives or elisions).
    let runnable: Vec<&str> = block
        .lines()
        .map(|l| l.split(" # ").next().unwrap().trim())
        .filter(|l| l.starts_with("hil ") && !l.contains(['[', '|', '(']))
        .filter(|l| !l.split_whitespace().any(|w| w == "..."))
        .collect();
    assert!(runnable.len() >= 4, "{runnable:?}");
    for line in &runnable {
        let words = line.split_whitespace().map(|w| w.trim_matches('"'));
        if let Err(e) = hil::cmd::Cli::try_parse_from(words) {
            panic!("`{line}` does not parse: {e}");
        }
    }
    assert!(runnable.iter().any(|l| l.contains("--freqs 5:30:2.5")), "{runnable:?}");
}

/// Runs `bin args`, expecting exit status 2 and one line of error on stderr naming `named`;
/// the OS's reason appears once.
fn one_line_error(bin: &str, args: &[&str], named: &str) {
    let out = Command::new(common::bin(bin)).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{bin} {args:?}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{bin} {args:?}: one line, got:\n{err}");
    assert!(err.contains(named), "{bin} {args:?}: {err}");
    assert_eq!(err.matches("No such file or directory").count(), 1, "{bin} {args:?}: the cause once: {err}");
}

#[test]
fn a_missing_file_is_one_line_and_exit_2_in_every_binary_that_reads_one() {
    let dir = scratch("readme-missing");
    let missing = dir.join("no-such.toml");
    let m = missing.to_str().unwrap();
    one_line_error("plant", &["params", "--config", m], m);
    one_line_error("plant", &["run", "--duration-s", "1", "--faults", m], m);
    one_line_error("plant", &["simulate", "--config", m], m);
    one_line_error("hil", &["run", "--viz", "none", "--config", m], m);
    one_line_error("hil", &["run", "--viz", "none", "--faults", m], m);
    let json = dir.join("no-such.json");
    let j = json.to_str().unwrap();
    let rrd = dir.join("out.rrd");
    one_line_error("viz", &["experiment", j, "--save", rrd.to_str().unwrap()], j);
    // The controller reads no file: its flags name only files it writes.
}

#[test]
fn the_controller_cmd_help_names_every_variable_hil_hands_the_command() {
    let variables = bridge::env::ALL.map(|(name, _)| name);
    let text = readme();
    for path in [&["run"][..], &["experiment", "passive"], &["stress"], &["chaos"], &["margin"]] {
        let h = help("hil", path);
        let missing: Vec<&str> = variables.iter().copied().filter(|v| !h.contains(v)).collect();
        assert!(missing.is_empty(), "hil {path:?} --help: --controller-cmd does not name {missing:?}");
    }
    let missing: Vec<&str> = variables.iter().copied().filter(|v| !text.contains(v)).collect();
    assert!(missing.is_empty(), "the README does not name {missing:?}");
}

#[test]
fn viz_without_a_viewer_to_spawn_says_so_in_one_line() {
    let dir = scratch("readme-no-viewer");
    let passive = dir.join("passive.json");
    std::fs::write(&passive, "[]").unwrap();
    // A PATH with no `rerun` on it.
    let out = Command::new(common::bin("viz")).arg("experiment").arg(&passive).env("PATH", &dir).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line, got:\n{err}");
    assert!(err.contains("cannot start a Rerun viewer") && err.contains("--save FILE.rrd"), "{err}");
}

/// The README's `This is `PATH`:` blocks are the files as they are, byte for byte (issue #39: a
/// README that showed two of a scenario's four expectations).
#[test]
fn a_file_the_readme_shows_is_shown_whole() {
    let text = readme().replace("This is\n`", "This is `");
    let mut shown = 0;
    for (at, _) in text.match_indices("This is `") {
        let rest = &text[at + "This is `".len()..];
        let Some((path, after)) = rest.split_once("`:\n\n```") else { continue };
        let body = after.split_once('\n').expect("a fenced block").1;
        let block = &body[..body.find("```\n").expect("a closed block")];
        let file = std::fs::read_to_string(format!("{}/../{path}", env!("CARGO_MANIFEST_DIR"))).unwrap();
        assert_eq!(block, file, "the README's block of {path} is not the file");
        shown += 1;
    }
    assert!(shown >= 1, "no `This is PATH:` block found in the README");
}
