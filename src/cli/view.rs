//! The flags every subcommand takes (docs/cli.md): how results are shown.
//!
//! - `--json`: one JSON object on stdout (for `monitor`, one per answer as always); an error
//!   is then also a JSON object on stdout, `{"error": {"kind", "message"}, "exit": N}`, as
//!   well as the message on stderr.
//! - `-q/--quiet`: no progress display and no informational lines on stderr (errors still
//!   are); the result itself is still printed on stdout.

use clap::Args as ClapArgs;
use serde::Serialize;

#[derive(ClapArgs, Clone, Copy, Debug, Default)]
pub struct View {
    /// Print the result as one JSON object on stdout (an error too: {"error": ..., "exit": N}).
    #[arg(long)]
    pub json: bool,
    /// No progress display and no informational messages on stderr (errors still are).
    #[arg(short, long)]
    pub quiet: bool,
}

impl View {
    /// Prints `value` as pretty JSON with `--json`, else `human`.
    pub fn print<T: Serialize>(
        &self,
        value: &T,
        human: impl FnOnce() -> String,
    ) -> anyhow::Result<()> {
        if self.json {
            println!("{}", serde_json::to_string_pretty(value)?);
        } else {
            print!("{}", human());
        }
        Ok(())
    }

    /// An informational line on stderr, unless quiet or JSON.
    pub fn note(&self, line: &str) {
        if !self.quiet && !self.json {
            eprintln!("{line}");
        }
    }
}

/// The JSON form of an error that ends a command with exit status `exit`.
pub fn error_json(kind: &str, message: &str, exit: i32) -> String {
    serde_json::json!({ "error": { "kind": kind, "message": message }, "exit": exit }).to_string()
}
