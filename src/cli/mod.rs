//! Argument parsing and dispatch. Library errors become exit codes here (and only here).

mod analyze;
mod audit;
mod certify;
mod gate;
mod inputs;
mod junit;
mod merge;
mod mission;
mod monitor;
mod progress;
mod report;
mod shell;
mod simulate;
mod tables;
mod train;
mod view;

use clap::{FromArgMatches, Parser, Subcommand};
use clfcert::error::Error;
use clfcert_cert::verdict::exit;
use clfcert_input::error::InputError;
use std::ffi::OsString;

/// Formal certification and audit of neural control Lyapunov functions for path following.
///
/// Exit status: 0 certified (audit: valid), 1 refuted (audit: invalid), 2 inconclusive,
/// 64 usage error, 65 bad input data, 70 internal error, 73 an output cannot be written.
/// Every subcommand takes --json (errors too become a JSON object on stdout) and -q.
#[derive(Parser)]
#[command(name = "clfcert", version, about, long_about = None, propagate_version = true)]
pub(crate) struct Cli {
    #[command(subcommand)]
    command: Command,
    #[command(flatten)]
    global: Global,
}

/// The options every subcommand takes.
#[derive(clap::Args)]
struct Global {
    /// Worker threads for proofs, audits and simulations [default: one per core]. (The
    /// monitor answers on one thread by design.)
    #[arg(long, global = true, value_name = "N")]
    threads: Option<usize>,
}

#[derive(Subcommand)]
enum Command {
    /// Prove the CLF conditions of a model on the Lyapunov region, or refute them.
    Certify(certify::Args),
    /// Re-check a certificate against a model and a vehicle file, without searching.
    Audit(audit::Args),
    /// Compute the certified figures: u_req, curvature limits, level sets, invariant sets.
    Analyze(analyze::Args),
    /// Certify missions: a path and start pose against the certified sets, the funnel
    /// against obstacles and the track.
    Mission(mission::Args),
    /// Simulate controllers in closed loop on paths: the paper's Table 1.
    Simulate(simulate::Args),
    /// Gate steering commands at runtime: JSON lines on stdin (or authenticated UDP on
    /// loopback) in, decisions out, proved to keep the state in the certified set.
    Monitor(monitor::Args),
    /// Audit a certificate for the car and write the monitor image `clfcert-monitor` (and the
    /// C library) builds the monitor from.
    MonitorImage(monitor::ImageArgs),
    /// Learn a CLF with the prover in the loop and write a certified model.
    Train(train::Args),
    /// The CI gate: every model in a directory has a certified certificate that
    /// re-verifies against the current files (DIR/manifest.toml).
    Gate(gate::Args),
    /// Write the reviewer's report of a certificate: one self-contained HTML file, written
    /// after a full re-audit by the independent checker.
    Report(report::Args),
    /// Join the partial certificates of a proof split with `certify --shard K/N`.
    Merge(merge::Args),
    /// Print the shell completion script for bash, zsh, fish, elvish or powershell.
    Completions(shell::CompletionArgs),
    /// Print the man page, or write one per subcommand into a directory.
    Man(shell::ManArgs),
}

impl Command {
    /// The subcommand's `--json` and `--quiet`.
    fn view(&self) -> view::View {
        match self {
            Command::Certify(a) => a.view,
            Command::Audit(a) => a.view,
            Command::Analyze(a) => a.view,
            Command::Mission(a) => a.view,
            Command::Simulate(a) => a.view,
            Command::Monitor(a) => a.view,
            Command::MonitorImage(a) => a.view,
            Command::Train(a) => a.view,
            Command::Gate(a) => a.view,
            Command::Report(a) => a.view,
            Command::Merge(a) => a.view,
            Command::Completions(a) => a.view,
            Command::Man(a) => a.view,
        }
    }
}

/// Runs the command line; returns the exit code.
pub fn main() -> i32 {
    let cli = match parse(std::env::args_os().collect()) {
        Ok(c) => c,
        Err(e) => {
            let code = match e.kind() {
                clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion => {
                    exit::OK
                }
                _ => exit::USAGE,
            };
            let _ = e.print();
            // Before parsing succeeds the flag is known only as a word of the command line.
            if code == exit::USAGE && std::env::args().any(|a| a == "--json") {
                let rendered = e.render().to_string();
                let first = rendered.lines().next().unwrap_or("").trim();
                let msg = first.strip_prefix("error: ").unwrap_or(first).to_string();
                println!("{}", view::error_json("usage", &msg, code));
            }
            return code;
        }
    };
    let view = cli.command.view();
    if let Some(n) = cli.global.threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global();
        if let Err(e) = pool {
            eprintln!("clfcert: error: --threads {n}: {e}");
            return exit::USAGE;
        }
    }
    let code = run(cli.command);
    if let Err((kind, message, code)) = code {
        eprintln!("clfcert: error: {message}");
        if view.json {
            println!("{}", view::error_json(kind, &message, code));
        }
        return code;
    }
    code.unwrap_or(exit::INTERNAL)
}

/// Parses the command line. clap builds every subcommand's arguments before it parses, ≈ 0.4
/// ms (a twentieth of a small certify, docs/benchmarks.md); so a command line that names a
/// subcommand first is parsed by a parser with only that subcommand built ([`alone`]), from
/// the same derived definitions. What that parser does not accept as it stands (help,
/// `--version`, any error) goes to the full parser, whose messages know every subcommand.
/// Where both accept a command line they give the same matches (`tests`).
fn parse(args: Vec<OsString>) -> Result<Cli, clap::Error> {
    let name = args.get(1).and_then(|n| n.to_str());
    if let Some(m) = name
        .and_then(alone)
        .and_then(|c| c.try_get_matches_from(&args).ok())
    {
        if let Ok(cli) = Cli::from_arg_matches(&m) {
            return Ok(cli);
        }
    }
    Cli::try_parse_from(args)
}

/// The command line's parser with only the subcommand `name` built, and the options every
/// subcommand takes (none for a name that is not a subcommand's).
fn alone(name: &str) -> Option<clap::Command> {
    use clap::Args;
    let sub = clap::Command::new(name.to_string());
    let sub = match name {
        "certify" => certify::Args::augment_args(sub),
        "audit" => audit::Args::augment_args(sub),
        "analyze" => analyze::Args::augment_args(sub),
        "mission" => mission::Args::augment_args(sub),
        "simulate" => simulate::Args::augment_args(sub),
        "monitor" => monitor::Args::augment_args(sub),
        "monitor-image" => monitor::ImageArgs::augment_args(sub),
        "train" => train::Args::augment_args(sub),
        "gate" => gate::Args::augment_args(sub),
        "report" => report::Args::augment_args(sub),
        "merge" => merge::Args::augment_args(sub),
        "completions" => shell::CompletionArgs::augment_args(sub),
        "man" => shell::ManArgs::augment_args(sub),
        _ => return None,
    };
    Some(Global::augment_args(clap::Command::new("clfcert")).subcommand(sub))
}

/// Runs a parsed command: its exit code, or the error's kind, message and exit code.
fn run(command: Command) -> Result<i32, (&'static str, String, i32)> {
    let run = std::panic::catch_unwind(|| match command {
        Command::Certify(a) => certify::run(a),
        Command::Audit(a) => audit::run(a),
        Command::Analyze(a) => analyze::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Report(a) => report::run(a),
        Command::Mission(a) => mission::run(a),
        Command::Monitor(a) => monitor::run(a),
        Command::MonitorImage(a) => monitor::image(a),
        Command::Train(a) => train::run(a),
        Command::Gate(a) => gate::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Completions(a) => shell::completions(a),
        Command::Man(a) => shell::man(a),
    });
    match run {
        Ok(Ok(code)) => Ok(code),
        Ok(Err(e)) => {
            let message = format!("{e:#}");
            if e.downcast_ref::<InputError>().is_some() {
                return Err(("input", message, exit::DATA));
            }
            Err(match e.downcast_ref::<Error>() {
                Some(Error::Input(_)) => ("input", message, exit::DATA),
                Some(Error::Usage(_)) => ("usage", message, exit::USAGE),
                Some(Error::Write { .. }) => ("output", message, exit::CANTCREAT),
                _ => ("internal", message, exit::INTERNAL),
            })
        }
        Err(_) => Err((
            "internal",
            "internal error (a bug: please report it with the command line)".into(),
            exit::INTERNAL,
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    fn argv(line: &str) -> Vec<OsString> {
        line.split_whitespace().map(OsString::from).collect()
    }

    /// What a parse matched: each argument's id, where its value came from and its raw
    /// values, then the subcommand's. (`ArgMatches` itself also compares, in a debug build,
    /// the ids each parser knew of, which differ.)
    fn matched(m: &clap::ArgMatches) -> Vec<String> {
        let mut v: Vec<String> = (m.ids())
            .map(|id| {
                let raw: Vec<_> = m.get_raw(id.as_str()).into_iter().flatten().collect();
                format!("{id} {:?} {raw:?}", m.value_source(id.as_str()))
            })
            .collect();
        v.sort();
        if let Some((name, sub)) = m.subcommand() {
            v.push(format!("> {name}"));
            v.extend(matched(sub));
        }
        v
    }

    /// Every subcommand has a parser of its own, with the arguments of the full parser's
    /// (names, actions, counts, defaults, and whether required, global or delimited).
    #[test]
    fn every_subcommand_is_built_alone_as_in_the_full_parser() {
        let mut full = Cli::command();
        full.build();
        for sub in full.get_subcommands().filter(|s| s.get_name() != "help") {
            let name = sub.get_name();
            let mut one = alone(name).unwrap_or_else(|| panic!("no parser of {name} alone"));
            one.build();
            let one = one.find_subcommand(sub.get_name()).expect("built");
            let ids = |c: &clap::Command| {
                let mut v: Vec<String> = (c.get_arguments())
                    .filter(|a| !matches!(a.get_id().as_str(), "help" | "version"))
                    .map(|a| {
                        let (id, long, short) = (a.get_id(), a.get_long(), a.get_short());
                        let how = (a.get_action(), a.get_num_args(), a.get_default_values());
                        let set = (
                            a.is_required_set(),
                            a.is_global_set(),
                            a.get_value_delimiter(),
                        );
                        format!("{id} {long:?} {short:?} {how:?} {set:?}")
                    })
                    .collect();
                v.sort();
                v
            };
            assert_eq!(ids(one), ids(sub), "{}", sub.get_name());
        }
        assert!(alone("help").is_none() && alone("--threads").is_none());
    }

    /// Where the parser of one subcommand accepts a command line, the full parser accepts
    /// it with the same matches; help, version and errors are left to the full parser.
    #[test]
    fn a_subcommand_alone_parses_as_the_full_parser() {
        let lines = [
            "clfcert certify m.json --vehicle v.toml",
            "clfcert certify m.json --vehicle v.toml -q --json --threads 1 --max-boxes 5",
            "clfcert certify m.json --vehicle v.toml --conditions decrease,roa --shard 1/4",
            "clfcert certify m.json --vehicle v.toml --claim invariance --speed 0.5,1",
            "clfcert audit c.json --model m.json --vehicle v.toml --with-z3 --json",
            "clfcert audit c.json --model m.json --vehicle v.toml --threads 2 --timeout 3",
            "clfcert analyze m.json --vehicle v.toml --json",
            "clfcert gate certificates/",
            "clfcert merge a.json b.json -o c.json",
            "clfcert completions bash",
            "clfcert man",
            "clfcert monitor-image c.json --model m.json --vehicle v.toml -o i.json",
        ];
        for line in lines {
            let args = argv(line);
            let one = alone(args[1].to_str().unwrap()).unwrap();
            let m = one.try_get_matches_from(&args);
            let m = m.unwrap_or_else(|e| panic!("{line}: {e}"));
            let full = Cli::command().try_get_matches_from(&args).expect(line);
            assert_eq!(matched(&full), matched(&m), "{line}");
            assert!(matched(&m).len() > 2, "{line}: {:?}", matched(&m));
            assert!(parse(args).is_ok(), "{line}");
        }
        // Guards `parse`: these the lone parser refuses, and the full parser's answer stands.
        for line in [
            "clfcert certify --help",
            "clfcert certify --version",
            "clfcert certify m.json",
            "clfcert certify m.json --vehicle v.toml --bogus",
            "clfcert audit",
        ] {
            let args = argv(line);
            let one = alone(args[1].to_str().unwrap()).unwrap();
            assert!(one.try_get_matches_from(&args).is_err(), "{line}");
            let full = Cli::command().try_get_matches_from(&args).map(|_| ());
            let kind = |r: Result<Cli, clap::Error>| r.map(|_| ()).map_err(|e| e.kind());
            assert_eq!(kind(parse(args)), full.map_err(|e| e.kind()), "{line}");
        }
    }
}
