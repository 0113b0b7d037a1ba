//! The example binaries' command line: `--name VALUE` options, `--name` switches,
//! positional arguments and `--help`, with one error path for all of them.
//!
//! A few dozen lines of our own rather than `clap`: every example links every
//! dev-dependency, and on the two-core machine the project is built on clap with its
//! derive macros adds most of a minute to a fresh build for what these binaries need.
//! Included by each example with `#[path = "common/args.rs"] mod args;`.
#![allow(dead_code)]

use std::str::FromStr;

/// One binary's parsed command line.
pub struct Args {
    bin: &'static str,
    usage: &'static str,
    values: Vec<(String, String)>,
    switches: Vec<String>,
    positional: Vec<String>,
}

impl Args {
    /// Parses the process's arguments. `usage` is printed (to stdout, exit 0) for `-h` or
    /// `--help`; `options` take a value, `switches` do not; `max_positional` bare words
    /// are allowed. Anything else (an unknown flag, an option without its value, an option
    /// given twice) prints the problem and a usage hint to stderr and exits with 2.
    pub fn parse(
        bin: &'static str,
        usage: &'static str,
        options: &[&str],
        switches: &[&str],
        max_positional: usize,
    ) -> Args {
        Self::parse_from(
            bin,
            usage,
            options,
            switches,
            max_positional,
            std::env::args().skip(1),
        )
    }

    /// [`Args::parse`] over given arguments (the binary's name not included).
    pub fn parse_from(
        bin: &'static str,
        usage: &'static str,
        options: &[&str],
        switches: &[&str],
        max_positional: usize,
        args: impl IntoIterator<Item = String>,
    ) -> Args {
        let mut out = Args {
            bin,
            usage,
            values: Vec::new(),
            switches: Vec::new(),
            positional: Vec::new(),
        };
        let mut it = args.into_iter();
        while let Some(a) = it.next() {
            if a == "-h" || a == "--help" {
                // Not println!: a reader that closes the pipe early (`| head`) is no error.
                use std::io::Write;
                let _ = writeln!(std::io::stdout(), "{}", usage.trim_end());
                std::process::exit(0);
            }
            // `--name=value` reads as `--name value`.
            let (name, inline) = match a.split_once('=') {
                Some((n, v)) if n.starts_with("--") => (n.to_owned(), Some(v.to_owned())),
                _ => (a.clone(), None),
            };
            if options.contains(&name.as_str()) {
                let Some(v) = inline.or_else(|| it.next()) else {
                    out.fail(&format!("{name} needs a value"));
                };
                if out.values.iter().any(|(n, _)| *n == name) {
                    out.fail(&format!("{name} given twice"));
                }
                out.values.push((name, v));
            } else if switches.contains(&name.as_str()) && inline.is_none() {
                out.switches.push(name);
            } else if a.starts_with('-') && a.len() > 1 && a.parse::<f64>().is_err() {
                out.fail(&format!("unknown argument `{a}`"));
            } else if out.positional.len() < max_positional {
                out.positional.push(a);
            } else {
                out.fail(&format!("unexpected argument `{a}`"));
            }
        }
        out
    }

    /// The value of option `name`, if given.
    pub fn value(&self, name: &str) -> Option<String> {
        self.values
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.clone())
    }

    /// The value of option `name`, or the usage error that it is required.
    pub fn required(&self, name: &str, what: &str) -> String {
        self.value(name)
            .unwrap_or_else(|| self.fail(&format!("{name} {what} is required")))
    }

    /// Option `name` parsed as `T`, if given; a value that does not parse is a usage error
    /// that says what was expected.
    pub fn parsed<T: FromStr>(&self, name: &str, expected: &str) -> Option<T> {
        self.value(name).map(|v| {
            v.parse()
                .unwrap_or_else(|_| self.fail(&format!("{name} must be {expected}, got `{v}`")))
        })
    }

    /// Whether switch `name` was given.
    pub fn switch(&self, name: &str) -> bool {
        self.switches.iter().any(|s| s == name)
    }

    /// Positional argument `i` parsed as `T`, if given.
    pub fn positional<T: FromStr>(&self, i: usize, expected: &str) -> Option<T> {
        self.positional.get(i).map(|v| {
            v.parse().unwrap_or_else(|_| {
                self.fail(&format!("argument {} must be {expected}, got `{v}`", i + 1))
            })
        })
    }

    /// Prints `bin: msg` and a usage hint to stderr and exits with 2.
    pub fn fail(&self, msg: &str) -> ! {
        let first = self.usage.lines().next().unwrap_or_default();
        eprintln!("{}: {msg}\n{first}\n(--help for more)", self.bin);
        std::process::exit(2)
    }
}

/// A number from the input, short enough to quote in a message: `1e308` stays `1e308`
/// rather than 309 digits.
pub fn short_num(x: f64) -> String {
    if x.is_finite() && x != 0.0 && !(1e-4..1e9).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Parses JSON into `T`; an error names the field at fault (`targets[3].xyz: invalid
/// type ...`), which serde's own message leaves out.
pub fn from_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, String> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        if path == "." {
            e.into_inner().to_string()
        } else {
            format!("`{path}`: {}", e.into_inner())
        }
    })
}
