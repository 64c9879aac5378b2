//! `clfcert merge PART… --output FILE`: joins the partial certificates of a sharded proof.

use super::view::View;
use clap::Args as ClapArgs;
use clfcert::certificate::write_atomic;
use clfcert::merge::merge;
use std::path::PathBuf;

#[derive(ClapArgs)]
pub struct Args {
    /// The partial certificates (`certify --shard K/N --certificate PART`), all N of them.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// Where to write the whole certificate.
    #[arg(long, short, value_name = "FILE")]
    pub output: PathBuf,
    #[command(flatten)]
    pub view: View,
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    let mut parts = Vec::new();
    for p in &a.parts {
        parts.push((p.clone(), clfcert_input::certificate::load_certificate(p)?));
    }
    let whole = merge(&parts)?;
    write_atomic(&a.output, whole.to_json().as_bytes())?;
    let out = serde_json::json!({
        "output": a.output.display().to_string(),
        "parts": parts.len(),
        "verdict": whole.verdict,
    });
    a.view.print(&out, || {
        format!(
            "merged {} parts into {} (verdict {}); check it with clfcert audit\n",
            parts.len(),
            a.output.display(),
            whole.verdict
        )
    })?;
    Ok(0)
}
