//! `clfcert simulate --path P... --model M --vehicle V --controller alg1,dlc,... --runs N`:
//! the paper's Table 1 for each path (docs/simulate.md).
//!
//! Exit status: 0 when every run of every controller was safe, 1 when some run was not
//! (a collision, a funnel exit or a lost car: for comparing controllers that is a finding,
//! not an error), 64/65 as elsewhere.

use super::inputs::{self, Inputs};
use super::tables::num;
use super::view::View;
use clap::Args as ClapArgs;
use clfcert::analyze::{Analyzer, Options as AnalyzeOptions};
use clfcert::conditions::Setup;
use clfcert::controllers::Build;
use clfcert::error::Error;
use clfcert::simulate::{DisturbanceMode, Funnel, Row, Run, Scenario, SimDisturbance};
use clfcert::{controllers, mission, simulate};
use clfcert_cert::ConditionKind;
use clfcert_cert::verdict::{Verdict, exit};
use clfcert_core::network::fast::FastNet;
use clfcert_input::path::files::load;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::io::IsTerminal;
use std::path::PathBuf;
use tabled::settings::Style;
use tabled::{Table, Tabled};

#[derive(ClapArgs)]
pub struct Args {
    /// Path files (TOML, CSV waypoints, F1TENTH track); the car starts at the file's `[car]`
    /// pose (default: on the path's start).
    #[arg(long = "path", value_name = "FILE", required = true)]
    pub paths: Vec<PathBuf>,
    /// The model: ONNX, or a JSON/TOML weight file.
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    #[command(flatten)]
    pub inputs: Inputs,
    /// Controllers, comma-separated: alg1, alg1-ff, dlc, mpc-low, mpc-high, stanley,
    /// pure-pursuit.
    #[arg(
        long = "controllers",
        visible_alias = "ctrl",
        value_delimiter = ',',
        default_value = "alg1,dlc,mpc-low,mpc-high"
    )]
    pub controllers: Vec<String>,
    /// Runs per controller and path.
    #[arg(long, default_value_t = 50)]
    pub runs: usize,
    /// Seed of the batch (run i of controller c is seeded from it: a batch is reproducible).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Control period (s).
    #[arg(long, default_value_t = 150e-6)]
    pub dt: f64,
    /// σ of the Gaussian noise on the initial d and θ (paper: 0.1).
    #[arg(long, default_value_t = 0.1)]
    pub init_noise: f64,
    /// σ of the measurement noise on d and θ (truncated at --meas-bound).
    #[arg(long, default_value_t = 0.0)]
    pub meas_noise: f64,
    /// Bound at which the measurement noise is truncated (m and rad).
    #[arg(long, default_value_t = 0.0)]
    pub meas_bound: f64,
    /// Steering rate limit (rad/s).
    #[arg(long)]
    pub rate_limit: Option<f64>,
    /// A disturbance acting on the car: |w_d| <= A m/s on d' (lateral slip) and
    /// |w_theta| <= B rad/s on theta' (yaw-rate error). The funnel the runs are judged
    /// against is certified for the vehicle file's [disturbance], not for this one.
    #[arg(long, value_name = "A,B")]
    pub disturbance: Option<String>,
    /// How the disturbance is chosen each control period.
    #[arg(long, value_enum, default_value_t = Mode::Random, requires = "disturbance")]
    pub disturbance_mode: Mode,
    /// An SVG of the trajectories: FILE.svg for one path, else a directory.
    #[arg(long, value_name = "FILE|DIR")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub view: View,
}

/// `--disturbance-mode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// Uniform in [-A, A] x [-B, B], drawn every control period.
    Random,
    /// The corner that increases V fastest at the true state.
    Adversarial,
}

fn disturbance(a: &Args) -> Result<Option<SimDisturbance>, Error> {
    let Some(s) = &a.disturbance else {
        return Ok(None);
    };
    let v: Vec<f64> = s.split(',').filter_map(|t| t.trim().parse().ok()).collect();
    let mode = match a.disturbance_mode {
        Mode::Random => DisturbanceMode::Random,
        Mode::Adversarial => DisturbanceMode::Adversarial,
    };
    match v.as_slice() {
        [d, t] if d.is_finite() && t.is_finite() && *d >= 0.0 && *t >= 0.0 => {
            Ok(Some(SimDisturbance {
                d: *d,
                theta: *t,
                mode,
            }))
        }
        _ => Err(Error::Usage(format!(
            "--disturbance {s:?}: expected A,B (m/s, rad/s; finite, >= 0)"
        ))),
    }
}

/// The `--json` output.
#[derive(Serialize, Deserialize, Debug)]
pub struct SimulateJson {
    pub scenarios: Vec<ScenarioJson>,
}

#[derive(Serialize, Deserialize, Debug)]
pub struct ScenarioJson {
    pub path: String,
    pub start: [f64; 2],
    pub funnel: Option<Funnel>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<SimDisturbance>,
    pub dt: f64,
    pub runs: usize,
    pub seed: u64,
    pub rows: Vec<Row>,
}

#[derive(Tabled)]
struct TableRow {
    controller: String,
    #[tabled(rename = "time/decision (ms)")]
    time: String,
    #[tabled(rename = "safe paths")]
    safe: String,
    #[tabled(rename = "avg max |d| (m)")]
    mean_max: String,
    #[tabled(rename = "max max |d| (m)")]
    max_max: String,
    #[tabled(rename = "avg steady L1 (m)")]
    steady: String,
    #[tabled(rename = "collisions / funnel exits / lost / starts outside ROA")]
    detail: String,
}

fn table(rows: &[Row]) -> String {
    let t: Vec<TableRow> = rows
        .iter()
        .map(|r| TableRow {
            controller: r.controller.clone(),
            time: num(r.time_ms),
            safe: format!("{}/{}", r.safe, r.runs),
            mean_max: num(r.mean_max_d),
            max_max: num(r.max_max_d),
            steady: r.mean_steady_l1.map_or("-".into(), num),
            detail: format!(
                "{} / {} / {} / {}",
                r.collisions, r.funnel_exits, r.lost, r.started_outside
            ),
        })
        .collect();
    Table::new(t).with(Style::sharp()).to_string()
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    let model = inputs::model(&a.model)?;
    let params = inputs::params(&a.inputs)?;
    let controller = inputs::controller(&model, &a.inputs.overrides)?;
    if !(a.dt > 0.0 && a.dt <= 0.1)
        || a.runs == 0
        || !(a.init_noise >= 0.0 && a.meas_noise >= 0.0 && a.meas_bound >= 0.0)
    {
        return Err(Error::Usage(
            "--dt must be in (0, 0.1] s, --runs >= 1, the noises >= 0".into(),
        )
        .into());
    }
    for c in &a.controllers {
        if !controllers::NAMES.contains(&c.as_str()) {
            return Err(Error::Usage(format!(
                "unknown controller {c:?} (known: {})",
                controllers::NAMES.join(", ")
            ))
            .into());
        }
    }
    let dist = disturbance(&a)?;
    let loaded = a
        .paths
        .iter()
        .map(|p| load(p))
        .collect::<Result<Vec<_>, _>>()?;
    let setup = Setup::new(model.network.clone(), params.clone(), controller);
    // The certified funnel (maximal ROA) and u_req, once for the model.
    let (funnel, tan_u_req) = {
        let base = mission::base(&setup, Default::default());
        let ok = base.outcome.get(ConditionKind::Decrease).map(|c| c.verdict)
            == Some(Verdict::Certified);
        let opts = AnalyzeOptions::default();
        let mut an = Analyzer::new(&setup, &opts);
        let funnel = match (ok, base.beta_star, base.beta_in) {
            (true, Some(bs), Some(bi)) if bi < bs => {
                let c = bs.next_down();
                let (d, _) = an.extents("roa", c, c);
                Some(Funnel {
                    d: d.outer,
                    level: c,
                    r_out: params.r_out,
                })
            }
            _ => None,
        };
        let tan = if ok {
            an.u_req(None).map(|u| u.tan.value[1])
        } else {
            None
        };
        (funnel, tan)
    };
    let fast = FastNet::new(&model.network);
    let total = (a.runs * a.controllers.len() * loaded.len()) as u64;
    let bar = (!a.view.quiet && std::io::stderr().is_terminal()).then(|| {
        let b = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} runs {elapsed} (eta {eta})")
                .expect("template"),
        );
        b
    });
    let tick = || {
        if let Some(b) = &bar {
            b.inc(1)
        }
    };
    let many = loaded.len() > 1;
    if let (true, Some(d)) = (many, &a.plot) {
        std::fs::create_dir_all(d).map_err(|e| {
            Error::Usage(format!(
                "--plot {}: cannot create the directory: {e}",
                d.display()
            ))
        })?;
    }
    let mut out = SimulateJson { scenarios: vec![] };
    let mut all_safe = true;
    for l in &loaded {
        let path = &l.path;
        let pose = l.car.unwrap_or(path.start);
        let proj = path.project(pose.pos(), pose.heading);
        let mut sc = Scenario::new(&params, proj.state, proj.s);
        sc.dt = a.dt;
        sc.init_noise = a.init_noise;
        sc.meas_noise = a.meas_noise;
        sc.meas_bound = a.meas_bound;
        sc.rate_limit = a.rate_limit;
        sc.funnel = funnel;
        sc.disturbance = dist;
        sc.record = if a.plot.is_some() { 0.05 } else { 0.0 };
        let build = Build {
            net: &model.network,
            plant: sc.plant(),
            learned: controller,
            tan_u_req,
        };
        // Check every controller builds before the batch.
        for c in &a.controllers {
            controllers::by_name(c, &build)?;
        }
        let make = |name: &str| controllers::by_name(name, &build).expect("checked above");
        let batches: Vec<(String, Vec<Run>)> = simulate::batch(
            &sc,
            path,
            &fast,
            &a.controllers,
            make,
            simulate::Seeds {
                runs: a.runs,
                seed: a.seed,
            },
            &tick,
        );
        let rows: Vec<Row> = batches.iter().map(|(n, r)| simulate::row(n, r)).collect();
        all_safe &= rows.iter().all(|r| r.safe == r.runs);
        if let Some(p) = &a.plot {
            let stem = path
                .file
                .file_stem()
                .map_or("path".into(), |s| s.to_string_lossy().into_owned());
            let file = if many {
                p.join(format!("{stem}.svg"))
            } else {
                p.clone()
            };
            simulate::plot::write(&file, path, funnel.map(|f| f.d), &batches)?;
            if !a.view.json {
                println!("figure: {}", file.display());
            }
        }
        if !a.view.json {
            println!(
                "{} ({}): start (d, theta) = ({}, {}), noise sigma {} on both, dt = {} s, {} runs, seed {}",
                path.name,
                path.file.display(),
                num(proj.state[0]),
                num(proj.state[1]),
                a.init_noise,
                a.dt,
                a.runs,
                a.seed
            );
            match funnel {
                Some(f) => println!(
                    "certified funnel (maximal ROA, V < {}): d in [{}, {}] m",
                    num(f.level),
                    num(f.d[0]),
                    num(f.d[1])
                ),
                None => println!("no certified funnel (the model's ROA is not certified)"),
            }
            println!("{}", table(&rows));
        }
        out.scenarios.push(ScenarioJson {
            path: path.file.display().to_string(),
            start: proj.state,
            funnel,
            disturbance: dist,
            dt: a.dt,
            runs: a.runs,
            seed: a.seed,
            rows,
        });
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if a.view.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    }
    Ok(if all_safe { exit::OK } else { exit::REFUTED })
}
