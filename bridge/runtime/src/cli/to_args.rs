//! A child process's command line from the same clap type that parses it. [`to_args`] turns a
//! value of a clap `Args` type back into the flags that parse to that value, reading each flag's
//! spelling from the type's own clap definition (a field's serde name is its clap id; a group
//! clap flattens is flattened by serde too, or is a section of its own), so that no flag is
//! written by hand a second time. A test of each type checks the round trip,
//! `parse(to_args(v)) == v`, for every field.

use serde_json::Value;

/// A value that has no flag of its type (a programming error, found by the round-trip tests).
#[derive(Debug, thiserror::Error)]
pub enum ArgsError {
    /// The value does not serialize to a table of fields.
    #[error("the arguments do not serialize to a table of fields: {0}")]
    NotATable(String),
    /// A field has no clap argument of its name, or one without a long flag.
    #[error("field `{0}` has no long flag in its clap type")]
    NoFlag(String),
    /// A field's value is not one a flag can carry (a list of lists or of tables).
    #[error("field `{0}`: a list of lists or of tables is not a flag's value")]
    Nested(String),
}

/// The flags that give `value` to a program whose command line flattens `T`: every field that is
/// set (`None` and `false` are left out: they are clap's defaults for options and switches),
/// numbers as Rust prints them (shortest text that parses back to the same bits).
pub fn to_args<T: serde::Serialize + clap::Args>(value: &T) -> Result<Vec<String>, ArgsError> {
    let command = T::augment_args(clap::Command::new("to_args"));
    let fields = match serde_json::to_value(value) {
        Ok(Value::Object(map)) => map,
        Ok(other) => return Err(ArgsError::NotATable(other.to_string())),
        Err(e) => return Err(ArgsError::NotATable(e.to_string())),
    };
    let mut out = Vec::new();
    flags(&command, fields, &mut out)?;
    Ok(out)
}

/// The command line that gives `value` to a program's subcommand `name`: `name` and the flags
/// [`to_args`] gives.
pub fn subcommand_args<T: serde::Serialize + clap::Args>(name: &str, value: &T) -> Result<Vec<String>, ArgsError> {
    let mut args = vec![name.to_string()];
    args.extend(to_args(value)?);
    Ok(args)
}

/// The flags of a table of fields; a field that holds a table is a section (serde nests what
/// clap flattens) and gives its own fields' flags.
fn flags(
    command: &clap::Command,
    fields: serde_json::Map<String, Value>,
    out: &mut Vec<String>,
) -> Result<(), ArgsError> {
    for (name, v) in fields {
        let arg = command.get_arguments().find(|a| a.get_id().as_str() == name);
        if let Value::Object(section) = v {
            flags(command, section, out)?;
            continue;
        }
        let long = arg.and_then(clap::Arg::get_long).ok_or_else(|| ArgsError::NoFlag(name.clone()))?;
        let flag = format!("--{long}");
        match v {
            Value::Null | Value::Bool(false) => {}
            Value::Bool(true) => out.push(flag),
            Value::Array(items) => {
                for item in items {
                    out.extend([flag.clone(), text(&name, &item)?]);
                }
            }
            other => out.extend([flag, text(&name, &other)?]),
        }
    }
    Ok(())
}

/// A scalar value as its flag's text.
fn text(name: &str, v: &Value) -> Result<String, ArgsError> {
    match v {
        Value::String(s) => Ok(s.clone()),
        Value::Number(n) => Ok(n.as_f64().filter(|_| n.is_f64()).map_or_else(|| n.to_string(), |x| x.to_string())),
        Value::Bool(b) => Ok(b.to_string()),
        Value::Null | Value::Array(_) | Value::Object(_) => Err(ArgsError::Nested(name.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Debug, Clone, Copy, PartialEq, clap::ValueEnum, serde::Serialize)]
    #[serde(rename_all = "kebab-case")]
    enum Shape {
        Round,
        FlatTop,
    }

    #[derive(Debug, PartialEq, clap::Args, serde::Serialize)]
    struct Inner {
        #[arg(long)]
        depth_m: Option<f64>,
    }

    #[derive(Debug, PartialEq, clap::Args, serde::Serialize)]
    struct Outer {
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        rate_hz: f64,
        #[arg(long = "count-of-things")]
        count: u64,
        #[arg(long)]
        fast: bool,
        #[arg(long, value_enum)]
        shape: Shape,
        #[arg(long)]
        tags: Vec<String>,
        #[command(flatten)]
        #[serde(flatten)]
        inner: Inner,
    }

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        outer: Outer,
    }

    #[test]
    fn a_value_and_its_flags_parse_back_to_the_same_value() {
        let v = Outer {
            rate_hz: -0.1 - 0.2,
            count: u64::MAX,
            fast: true,
            shape: Shape::FlatTop,
            tags: vec!["a b".into(), "c".into()],
            inner: Inner { depth_m: Some(1e-300) },
        };
        let args = to_args(&v).unwrap();
        assert!(args.contains(&"--count-of-things".to_string()) && args.contains(&"flat-top".to_string()), "{args:?}");
        let back = Cli::try_parse_from(std::iter::once("t".to_string()).chain(args.clone())).unwrap().outer;
        assert_eq!(back, v, "{args:?}");
        let unset = Outer { fast: false, inner: Inner { depth_m: None }, tags: vec![], ..v };
        let args = to_args(&unset).unwrap();
        assert!(!args.iter().any(|a| a == "--fast" || a == "--depth-m" || a == "--tags"), "{args:?}");
    }

    #[test]
    fn a_field_without_a_flag_is_an_error_not_a_silent_loss() {
        #[derive(clap::Args, serde::Serialize)]
        struct Odd {
            #[arg(long)]
            a: u32,
            #[arg(skip)]
            hidden_from_clap: u32,
        }
        let e = to_args(&Odd { a: 1, hidden_from_clap: 2 }).unwrap_err();
        assert!(e.to_string().contains("hidden_from_clap"), "{e}");
    }
}
