//! `clfcert gate DIR [--json] [--junit FILE]`: the CI gate (clfcert::gate). Exit 0 when every model of
//! the directory has a certified certificate that re-verifies against the current files,
//! 1 naming each failure otherwise, 65 when the manifest cannot be read.

use super::view::View;
use clap::Args as ClapArgs;
use clfcert::gate::gate;
use clfcert_cert::verdict::exit;
use std::path::PathBuf;

#[derive(ClapArgs)]
pub struct Args {
    /// The directory (with its manifest.toml).
    pub dir: PathBuf,
    /// Also write the result as JUnit XML (one test case per model) for CI systems.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Fail every model whose audit is not done after this many seconds (counted from the
    /// start, over the whole gate).
    #[arg(long, value_name = "SECONDS")]
    pub timeout: Option<f64>,
    #[command(flatten)]
    pub view: View,
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    let deadline = super::inputs::deadline(a.timeout)?;
    let r = gate(&a.dir, deadline)?;
    if let Some(f) = &a.junit {
        let xml = super::junit::gate(&r, &a.dir.display().to_string());
        clfcert::certificate::write_atomic(f, xml.as_bytes())?;
    }
    if a.view.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        for m in &r.models {
            let v = m.verdict.map_or("unreadable", |v| v.as_str());
            if m.ok {
                println!("ok    {} ({v}, re-verified in {:.2} s)", m.model, m.seconds);
            } else {
                println!("FAIL  {} ({v})", m.model);
                for p in &m.problems {
                    println!("        {p}");
                }
            }
        }
        for u in &r.unlisted {
            println!("FAIL  {u}: a model file not listed in manifest.toml (no certificate)");
        }
        println!(
            "gate {}: {}",
            a.dir.display(),
            if r.ok { "passed" } else { "FAILED" }
        );
    }
    Ok(if r.ok { exit::OK } else { exit::REFUTED })
}
