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

use clap::{Parser, Subcommand};
use clfcert::error::Error;
use clfcert_cert::verdict::exit;
use clfcert_input::error::InputError;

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
    let cli = match Cli::try_parse() {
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
    if let Some(n) = cli.threads {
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
