//! `clfcert mission PATH... --model M --vehicle V [--start x,y,heading] [--dt S] [--json]
//! [--plot FILE|DIR] [--certificate FILE|DIR] [--monitor-config FILE | --no-monitor]`.
//!
//! Exit status: the worst verdict of the missions — 0 all certified, 1 one rejected,
//! 2 one inconclusive (and none rejected); 65 on an unreadable model, vehicle or path file
//! (every file is read before any work, so nothing is written half-way).

use super::inputs::{self, Inputs};
use super::tables::{interval, num};
use super::view::View;
use clap::Args as ClapArgs;
use clfcert::certificate::write_atomic;
use clfcert::conditions::Setup;
use clfcert::error::Error;
use clfcert::mission;
use clfcert::mission::{Checked, MissionVerdict, Options, Report};
use clfcert_cert::Pose;
use clfcert_input::error::InputError;
use clfcert_input::path::files::load;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use tabled::settings::Style;
use tabled::{Table, Tabled};

#[derive(ClapArgs)]
pub struct Args {
    /// Path files: TOML (segments, obstacles), CSV waypoints `x,y`, or an F1TENTH track CSV.
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
    /// The model: ONNX, or a JSON/TOML weight file.
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    #[command(flatten)]
    pub inputs: Inputs,
    /// The car's start pose in the world frame, x,y,heading (m, m, rad); overrides the path
    /// file's (default: the path's start, heading along it).
    #[arg(long, value_name = "X,Y,HEADING", allow_hyphen_values = true)]
    pub start: Option<String>,
    /// A sampling period in seconds: the funnel then includes the proved rise ε of V over
    /// one period (the level the runtime monitor guards).
    #[arg(long, value_name = "S")]
    pub dt: Option<f64>,
    /// Relative tolerance of the certified bisections.
    #[arg(long, default_value_t = 1e-3)]
    pub tol: f64,
    /// Write an SVG of each mission: FILE.svg for one path, else a directory.
    #[arg(long, value_name = "FILE|DIR")]
    pub plot: Option<PathBuf>,
    /// Write a certificate of each certified mission (checked by `clfcert audit --path`):
    /// FILE for one path, else a directory (`<path stem>.mission.json`).
    #[arg(long, value_name = "FILE|DIR")]
    pub certificate: Option<PathBuf>,
    /// The runtime monitor's configuration (TOML, as for `clfcert monitor --config`): c_m is
    /// chosen so that the monitor's first check at the start passes (default: the monitor's
    /// default configuration).
    #[arg(long, value_name = "FILE", conflicts_with = "no_monitor")]
    pub monitor_config: Option<PathBuf>,
    /// No runtime monitor will run: c_m need not cover the monitor's first step.
    #[arg(long)]
    pub no_monitor: bool,
    /// Also write the reviewer's report (HTML) of the mission certificate, after re-auditing
    /// it with the independent checker: one path only, with --certificate FILE (a mission
    /// that is not certified has no certificate, and so no report).
    #[arg(long, value_name = "FILE", requires = "certificate")]
    pub report: Option<PathBuf>,
    #[command(flatten)]
    pub view: View,
}

/// The `--json` output: one report per path, in the order given, and the worst verdict.
#[derive(Serialize, Deserialize, Debug)]
pub struct MissionsJson {
    pub verdict: MissionVerdict,
    pub missions: Vec<Report>,
    /// Certificates written, one per certified mission (with `--certificate`).
    pub certificates: Vec<String>,
}

fn parse_pose(s: &str) -> Result<Pose, Error> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .unwrap_or_default();
    match v.as_slice() {
        [x, y, h] if x.is_finite() && y.is_finite() && h.is_finite() => Ok(Pose {
            x: *x,
            y: *y,
            heading: *h,
        }),
        _ => Err(Error::Input(InputError::at(
            Path::new("command line"),
            "--start",
            format!("{s:?}: expected x,y,heading (three finite numbers)"),
        ))),
    }
}

#[derive(Tabled)]
struct Row {
    path: String,
    verdict: String,
    #[tabled(rename = "start (d, theta)")]
    start: String,
    #[tabled(rename = "funnel level c_m")]
    level: String,
    #[tabled(rename = "deviation d [m]")]
    deviation: String,
    #[tabled(rename = "funnel [-right, left] m")]
    funnel: String,
    #[tabled(rename = "max |kappa| < limit")]
    curvature: String,
    obstacles: String,
}

fn row(r: &Report) -> Row {
    let f = r.funnel.as_ref();
    let k = r.curvature.path[0].abs().max(r.curvature.path[1].abs());
    Row {
        path: r.path.clone(),
        verdict: format!("{:?}", r.verdict).to_lowercase(),
        start: format!(
            "({}, {})",
            num(0.5 * (r.start_state[0][0] + r.start_state[0][1])),
            num(0.5 * (r.start_state[1][0] + r.start_state[1][1]))
        ),
        level: f.map_or("-".into(), |f| num(f.c_m)),
        deviation: f.map_or("-".into(), |f| interval(Some(f.deviation.outer))),
        funnel: f.map_or("-".into(), |f| {
            format!("[-{}, {}]", num(f.right), num(f.left))
        }),
        curvature: match &r.curvature.limit {
            Some(l) if l.kind == "vehicle" => format!("{} (in the vehicle range)", num(k)),
            Some(l) => format!(
                "{} {} {} ({})",
                num(k),
                if r.curvature.ok { "<" } else { "NOT <" },
                num(l.value),
                l.kind
            ),
            None => format!("{} (no limit)", num(k)),
        },
        obstacles: if r.obstacles.is_empty() {
            "-".into()
        } else {
            let bad = r.obstacles.iter().filter(|o| !o.ok).count();
            let clear = r
                .obstacles
                .iter()
                .filter_map(|o| o.clearance)
                .fold(f64::INFINITY, f64::min);
            format!(
                "{} of {} clear{}",
                r.obstacles.len() - bad,
                r.obstacles.len(),
                if clear.is_finite() {
                    format!(" (>= {} m)", num(clear))
                } else {
                    String::new()
                }
            )
        },
    }
}

/// The human report: one table, then each mission's reasons, warnings and guarantee.
pub fn human(reports: &[Report], reproduce: &dyn Fn(f64) -> String) -> String {
    let rows: Vec<Row> = reports.iter().map(row).collect();
    let mut s = format!("{}\n", Table::new(rows).with(Style::sharp()));
    for r in reports {
        s += &format!("{} ({}):\n", r.path, r.path_file);
        for w in &r.warnings {
            s += &format!("  WARNING: {w}\n");
        }
        for why in &r.reasons {
            s += &format!("  rejected: {why}\n");
        }
        for o in r.offences.iter().take(8) {
            s += &format!(
                "  {} at s in [{:.3}, {:.3}] m ({} piece{}), worst near ({:.3}, {:.3}): {}\n",
                o.check,
                o.s[0],
                o.s[1],
                o.pieces,
                if o.pieces == 1 { "" } else { "s" },
                o.at[0],
                o.at[1],
                o.what
            );
        }
        if r.offences.len() > 8 {
            s += &format!(
                "  ... {} more sections, ordered by severity (all in --json and marked in --plot)\n",
                r.offences.len() - 8
            );
        }
        if let (Some(l), Some(f)) = (&r.curvature.limit, &r.funnel) {
            if l.kind == "vehicle" {
                s += &format!(
                    "  curvature: inside the vehicle file's range, on which decrease is certified on all of A; controller: {}\n",
                    l.controller
                );
            } else {
                s += &format!(
                    "  curvature limit: |kappa| < {} ({}), controller: {}\n",
                    num(l.value),
                    l.kind,
                    l.controller
                );
                if l.kind == "direct" {
                    s += &format!("  the limit is reproduced by: {}\n", reproduce(f.c_m));
                }
            }
            s += &format!(
                "  funnel S_c_m: c_m = {} (V(x0) in {}, beta_in <= {}{}), beta* >= {}; theta {}\n",
                num(f.c_m),
                interval(Some(f.c0)),
                num(f.beta_in),
                f.epsilon
                    .map(|e| format!(", eps = {}", num(e)))
                    .unwrap_or_default(),
                num(f.beta_star),
                interval(Some(f.theta.outer))
            );
        }
        if let Some([b, a]) = r.end_extension {
            s += &format!(
                "  open path: obstacles also checked {} m behind the start and {} m past the end; the guarantee ends where the rear axle reaches the end\n",
                num(b),
                num(a)
            );
        }
        if r.verdict == MissionVerdict::Certified {
            s += "  certified: the state stays in the funnel for the whole path\n";
        }
    }
    s
}

fn target(base: &Path, many: bool, stem: &str, ext: &str) -> PathBuf {
    if many {
        base.join(format!("{stem}{ext}"))
    } else {
        base.to_path_buf()
    }
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    let model = inputs::model(&a.model)?;
    let params = inputs::params(&a.inputs)?;
    let controller = inputs::controller(&model, &a.inputs.overrides)?;
    let start = a.start.as_deref().map(parse_pose).transpose()?;
    let monitor = match (&a.monitor_config, a.no_monitor) {
        (_, true) => None,
        (Some(f), false) => Some(clfcert_monitor::Config::load(f)?),
        (None, false) => Some(clfcert_monitor::Config::default()),
    };
    if !(a.tol > 0.0 && a.tol < 0.5) || a.dt.is_some_and(|d| !(d > 0.0 && d < 1.0)) {
        return Err(Error::Usage("--tol must be in (0, 0.5) and --dt in (0, 1) s".into()).into());
    }
    // Read every path before any work.
    let loaded = a
        .paths
        .iter()
        .map(|p| load(p))
        .collect::<Result<Vec<_>, InputError>>()?;
    let many = loaded.len() > 1;
    if many && a.report.is_some() {
        return Err(Error::Usage("--report takes one path file".into()).into());
    }
    let mut stems: Vec<String> = loaded
        .iter()
        .map(|l| {
            l.path
                .file
                .file_stem()
                .map_or("path".into(), |s| s.to_string_lossy().into_owned())
        })
        .collect();
    for i in 0..stems.len() {
        if stems[..i].contains(&stems[i]) {
            stems[i] = format!("{}-{}", stems[i], i + 1);
        }
    }
    for (dir, what) in [(&a.plot, "--plot"), (&a.certificate, "--certificate")] {
        if let (true, Some(d)) = (many, dir) {
            std::fs::create_dir_all(d).map_err(|e| {
                Error::Usage(format!(
                    "{what} {}: cannot create the directory: {e}",
                    d.display()
                ))
            })?;
        }
    }
    let setup = Setup::new(model.network.clone(), params, controller);
    let opts = Options {
        start,
        dt: a.dt,
        tol: a.tol,
        monitor,
        ..Options::default()
    };
    let bar = super::progress::Bar::new(a.view.json || a.view.quiet);
    bar.phase("the model's certificate and figures");
    let base = mission::base(&setup, Default::default());
    let checked: Vec<Checked> = loaded
        .iter()
        .enumerate()
        .map(|(i, l)| {
            bar.phase(&format!(
                "mission {} of {}: {} (limit, funnel, geometry)",
                i + 1,
                loaded.len(),
                l.path.file.display()
            ));
            mission::check(&setup, &base, &l.path, l.car, &opts)
        })
        .collect();
    bar.finish();
    let mut written = Vec::new();
    let mut reported = None;
    for ((c, l), stem) in checked.iter().zip(&loaded).zip(&stems) {
        if let Some(p) = &a.plot {
            let file = target(p, many, stem, ".svg");
            mission::plot::write(&file, &l.path, &c.report, &setup.params)?;
            if !a.view.json {
                println!("figure: {}", file.display());
            }
        }
        if let (Some(dir), Some(cert)) = (&a.certificate, c.certificate(&model, &setup, &base)) {
            let file = target(dir, many, stem, ".mission.json");
            write_atomic(&file, cert.to_json().as_bytes())?;
            written.push(file.display().to_string());
            if let Some(out) = &a.report {
                let req = super::report::Request {
                    certificate_file: &file,
                    model_file: &a.model,
                    model: &model,
                    params: &setup.params,
                    controller,
                    inputs: &a.inputs,
                    path_file: Some(&l.path.file),
                    path: Some(&l.path),
                    monitor: opts.monitor,
                    z3_timeout: 20_000,
                    deadline: None, // `mission` has no time budget
                };
                let audit = super::report::write(&cert, &req, out)?;
                reported = Some((
                    out.clone(),
                    clfcert_report::banner::banner(&cert, &audit).title,
                ));
            }
        }
    }
    let reports: Vec<Report> = checked.into_iter().map(|c| c.report).collect();
    let worst = reports
        .iter()
        .map(|r| r.verdict)
        .max()
        .unwrap_or(MissionVerdict::Inconclusive);
    if a.view.json {
        let out = MissionsJson {
            verdict: worst,
            missions: reports,
            certificates: written,
        };
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        let mut cmd = format!(
            "clfcert analyze {} --vehicle {}",
            a.model.display(),
            a.inputs.vehicle.display()
        );
        for o in a.inputs.overrides.args() {
            cmd += &format!(" {o}");
        }
        if a.tol != 1e-3 {
            cmd += &format!(" --tol {}", a.tol);
        }
        print!(
            "{}",
            human(&reports, &|c_m| format!("{cmd} --level {c_m:?}"))
        );
        for w in &written {
            println!("certificate: {w}");
        }
        if a.certificate.is_some() && written.len() < reports.len() {
            println!("(no certificate for a mission that is not certified)");
        }
        match &reported {
            Some((out, title)) => println!("report: {} ({title})", out.display()),
            None if a.report.is_some() => println!("(no report: the mission is not certified)"),
            None => {}
        }
    }
    Ok(worst.exit_code())
}
