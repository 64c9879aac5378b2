//! `clfcert completions SHELL` and `clfcert man [--dir DIR]`: shell completions and man
//! pages generated from the same clap definitions the parser uses (so they never drift).

use super::view::View;
use clap::{Args as ClapArgs, CommandFactory};
use clap_complete::Shell;
use std::path::PathBuf;

#[derive(ClapArgs)]
pub struct CompletionArgs {
    /// The shell: bash, zsh, fish, elvish or powershell.
    #[arg(value_enum)]
    pub shell: Shell,
    #[command(flatten)]
    pub view: View,
}

#[derive(ClapArgs)]
pub struct ManArgs {
    /// Write clfcert.1 and one page per subcommand (clfcert-certify.1, …) into DIR; without
    /// it, print clfcert.1 on stdout.
    #[arg(long, value_name = "DIR")]
    pub dir: Option<PathBuf>,
    #[command(flatten)]
    pub view: View,
}

pub fn completions(a: CompletionArgs) -> anyhow::Result<i32> {
    let mut cmd = super::Cli::command();
    let mut script = Vec::new();
    clap_complete::generate(a.shell, &mut cmd, "clfcert", &mut script);
    let script = String::from_utf8_lossy(&script).into_owned();
    let out = serde_json::json!({ "shell": a.shell.to_string(), "script": script });
    a.view.print(&out, || script.clone())?;
    Ok(0)
}

pub fn man(a: ManArgs) -> anyhow::Result<i32> {
    let cmd = super::Cli::command();
    let Some(dir) = a.dir else {
        clap_mangen::Man::new(cmd).render(&mut std::io::stdout())?;
        return Ok(0);
    };
    let mut written = Vec::new();
    let mut page = |c: clap::Command, name: String| -> anyhow::Result<()> {
        let mut buf = Vec::new();
        clap_mangen::Man::new(c).render(&mut buf)?;
        let file = dir.join(format!("{name}.1"));
        clfcert::certificate::write_atomic(&file, &buf)?;
        written.push(file.display().to_string());
        Ok(())
    };
    std::fs::create_dir_all(&dir).map_err(|e| clfcert::error::Error::Write {
        path: dir.clone(),
        source: e,
    })?;
    for sub in cmd.get_subcommands() {
        let name = format!("clfcert-{}", sub.get_name());
        page(sub.clone().name(name.clone()), name)?;
    }
    page(cmd.clone(), "clfcert".into())?;
    let out = serde_json::json!({ "pages": written });
    a.view.print(&out, || {
        format!("{} man pages in {}\n", written.len(), dir.display())
    })?;
    Ok(0)
}
