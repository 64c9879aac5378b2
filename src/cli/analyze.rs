//! `clfcert analyze MODEL --vehicle V [--start d,theta] [--json] [--plot DIR]`.

use super::inputs::{self, Inputs};
use super::tables::{interval, num};
use super::view::View;
use clap::Args as ClapArgs;
use clfcert::analyze::{
    Analysis, DisturbanceMargins, Extent, Figure, Options, PaperUReq, analyze, plot,
};
use clfcert::conditions::Setup;
use clfcert::error::Error;
use clfcert_cert::Disturbance;
use clfcert_cert::verdict::{Verdict, exit};
use clfcert_input::error::InputError;
use std::path::{Path, PathBuf};

#[derive(ClapArgs)]
pub struct Args {
    /// The model: ONNX, or a JSON/TOML weight file.
    pub model: PathBuf,
    #[command(flatten)]
    pub inputs: Inputs,
    /// A start state d_e,theta_e (m, rad): its invariant set and certified deviation.
    #[arg(long, value_name = "D,THETA", allow_hyphen_values = true)]
    pub start: Option<String>,
    /// The sampling period for the sampled-time steady state, in seconds.
    #[arg(long, default_value_t = 150e-6)]
    pub dt: f64,
    /// Relative tolerance of the certified bisections.
    #[arg(long, default_value_t = 1e-3)]
    pub tol: f64,
    /// Skip the direct curvature limits (the slowest figures).
    #[arg(long)]
    pub no_direct: bool,
    /// A level C in [beta_in, beta*): the extents of S_C and the direct curvature limit on
    /// S_C ∩ A, as a mission with funnel level c_m = C computes them (`mission` prints the
    /// command that reproduces its limit).
    #[arg(long, value_name = "C")]
    pub level: Option<f64>,
    /// Skip the disturbance margin.
    #[arg(long)]
    pub no_disturbance: bool,
    /// The direction of the disturbance margin: a0 (m/s of lateral slip), b0 (rad/s of
    /// yaw-rate error), both >= 0 and not both 0. Default: v, v*tan(u_max)/L (the car's own
    /// lateral speed and yaw-rate authority).
    #[arg(long, value_name = "A0,B0", conflicts_with = "no_disturbance")]
    pub disturbance_direction: Option<String>,
    /// Write SVG figures into DIR.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Write a certificate of the conditions the figures rest on, with every figure and the
    /// proofs of its certified side (checked by `clfcert audit`).
    #[arg(long, value_name = "FILE")]
    pub certificate: Option<PathBuf>,
    #[command(flatten)]
    pub view: View,
}

fn fig(f: &Option<Figure>) -> String {
    f.as_ref()
        .map(|f| {
            format!(
                "{} ({} side certified)",
                interval(Some(f.value)),
                if f.sound == clfcert_cert::Sound::Lower {
                    "lower"
                } else {
                    "upper"
                }
            )
        })
        .unwrap_or("-".into())
}

fn ext(e: &Option<Extent>) -> String {
    e.map(|e| {
        format!(
            "outer {}  inner {}",
            interval(Some(e.outer)),
            interval(Some(e.inner))
        )
    })
    .unwrap_or("-".into())
}

pub fn human(a: &Analysis) -> String {
    let mut s = format!(
        "clfcert analyze ({}); decrease on A: {}, beta_in < beta*: {}\n",
        a.network, a.decrease, a.roa_condition
    );
    s += &format!("beta*  = min V on |x| = r_out   {}\n", fig(&a.beta_star));
    s += &format!("beta_in = max V on |x| <= r_in  {}\n", fig(&a.beta_in));
    s += &format!(
        "region of attraction certified: {}\n",
        if a.roa_certified { "yes" } else { "NO" }
    );
    if let Some(u) = &a.u_req.sign_aware {
        s += &format!(
            "u_req (sign-aware, on A): tan u_req in {}  u_req in {} rad = {} deg  tan(u_req)/L in {}  (upper side certified)\n",
            interval(Some(u.tan.value)),
            interval(Some(u.rad)),
            interval(Some(u.deg)),
            interval(Some(u.tan_over_l))
        );
    }
    if let Some(u) = &a.u_req.sign_aware_roa {
        s += &format!(
            "u_req (sign-aware, on S_c ∩ A): tan u_req in {}  u_req in {} deg\n",
            interval(Some(u.tan.value)),
            interval(Some(u.deg))
        );
    }
    match &a.u_req.paper {
        PaperUReq::Unbounded { note, .. } => {
            s += &format!("u_req (paper, Eq. 4): unbounded: {note}\n")
        }
        PaperUReq::Undetermined { note } => {
            s += &format!("u_req (paper, Eq. 4): not determined ({note})\n")
        }
    }
    let c = &a.curvature_limit;
    let show = |v: &Option<[f64; 2]>| {
        v.map(|x| format!("{} (R >= {} m)", interval(Some(x)), num(1.0 / x[0])))
            .unwrap_or("-".into())
    };
    s += "curvature limits, |kappa| < limit (1/m; lower side certified):\n";
    s += &format!(
        "  on A (d_max = {}):  paper {}  exact {}  direct {}\n",
        c.d_max.a.map_or("-".into(), num),
        show(&c.paper.a),
        show(&c.exact.a),
        show(&c.direct.a)
    );
    s += &format!(
        "  on S_c ∩ A (d_max = {}):  paper {}  exact {}  direct {}\n",
        c.d_max.roa.map_or("-".into(), num),
        show(&c.paper.roa),
        show(&c.exact.roa),
        show(&c.direct.roa)
    );
    if let Some(l) = &a.level {
        s += &format!(
            "  on S_C ∩ A at --level C = {:?} (d_max = {}; d {}, theta {}):  direct {}\n",
            l.c,
            num(l.d_max),
            ext(&Some(l.d)),
            ext(&Some(l.theta)),
            show(&l.direct)
        );
    }
    if let Some(r) = &a.roa {
        s += &format!(
            "maximal ROA S_c, c = {}: d {}; theta {}; paving {} inside / {} boundary boxes\n",
            num(r.c),
            ext(&Some(r.d)),
            ext(&Some(r.theta)),
            r.paving.inside.len(),
            r.paving.boundary.len()
        );
    }
    if let Some(t) = a.on_path_theta {
        s += &format!(
            "start states on the path (d = 0) certified inside for theta in {}\n",
            interval(Some(t))
        );
    }
    if let Some(f) = &a.from_start {
        s += &format!(
            "from ({}, {}): V(x0) in {}, certified inside: {}; level max(c0, beta_in) in {}\n  deviation d {}\n  theta {}\n",
            f.state[0],
            f.state[1],
            interval(Some(f.c0)),
            if f.inside { "yes" } else { "NO" },
            interval(Some(f.level)),
            ext(&f.deviation),
            ext(&f.theta)
        );
    }
    if let Some(t) = &a.convergence_time_s {
        s += &format!(
            "convergence into |x| < r_in from S_c (minimising input): at most {} s\n",
            num(t.value[1])
        );
    }
    if let Some(st) = &a.steady_state_deviation {
        s += &format!(
            "steady-state deviation, continuous time (S_beta_in): d {}\n",
            ext(&Some(st.continuous))
        );
        if let Some(sm) = &st.sampled {
            s += &format!(
                "steady-state deviation, sampled dt = {} s (S_beta_in+eps, eps = {}): d {}\n",
                sm.dt,
                num(sm.epsilon),
                ext(&Some(sm.deviation))
            );
        }
    }
    if let Some(d) = &a.disturbance {
        s += &disturbance(d);
    }
    if let Some(u) = &a.ultimate_bound {
        s += &format!(
            "ultimate bound under the vehicle's disturbance: the state converges into S_c, c in {} (upper side certified): d {}; theta {}\n",
            interval(Some(u.level.value)),
            ext(&Some(u.d)),
            ext(&Some(u.theta))
        );
    }
    for n in &a.notes {
        s += &format!("note: {n}\n");
    }
    s += &format!("({} proofs, {:.2} s)\n", a.proofs, a.seconds);
    s
}

fn disturbance(d: &DisturbanceMargins) -> String {
    let mut s = format!(
        "disturbance margin along (a0, b0) = ({} m/s, {} rad/s){}; |w_d| <= f*a0, |w_theta| <= f*b0 withstood for f up to the lower end (certified), refuted at the upper end where a state is given:\n",
        num(d.direction.d),
        num(d.direction.theta),
        if d.default_direction {
            " = (v, v tan(u_max)/L)"
        } else {
            ""
        }
    );
    for (name, m) in [("A", &d.a), ("S_c ∩ A", &d.roa)] {
        let Some(m) = m else {
            s += &format!("  on {name}: -\n");
            continue;
        };
        let at = m
            .counterexample
            .map_or("not proved (no counterexample found)".into(), |x| {
                format!("refuted at (d, theta) = ({}, {})", num(x[0]), num(x[1]))
            });
        s += &format!(
            "  on {name}: f in {}  slip {} m/s  yaw-rate error {} rad/s = {} deg/s; upper end {at}\n",
            interval(Some(m.fraction)),
            interval(Some(m.d_m_s)),
            interval(Some(m.theta_rad_s)),
            interval(Some(m.theta_deg_s)),
        );
    }
    s
}

/// Parses `--disturbance-direction a0,b0`.
fn direction(s: &str) -> Result<Disturbance, Error> {
    let v: Vec<f64> = s.split(',').filter_map(|t| t.trim().parse().ok()).collect();
    match v.as_slice() {
        [a, b]
            if a.is_finite()
                && b.is_finite()
                && *a >= 0.0
                && *b >= 0.0
                && (*a > 0.0 || *b > 0.0) =>
        {
            Ok(Disturbance { d: *a, theta: *b })
        }
        _ => Err(Error::Usage(format!(
            "--disturbance-direction {s:?}: expected a0,b0 (finite, >= 0, not both 0)"
        ))),
    }
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    let model = inputs::model(&a.model)?;
    let params = inputs::params(&a.inputs)?;
    let controller = inputs::controller(&model, &a.inputs.overrides)?;
    let start = match &a.start {
        None => None,
        Some(s) => {
            let v: Vec<f64> = s.split(',').filter_map(|t| t.trim().parse().ok()).collect();
            match v.as_slice() {
                [d, t] if d.is_finite() && t.is_finite() => Some([*d, *t]),
                _ => {
                    return Err(Error::Input(InputError::at(
                        Path::new("command line"),
                        "--start",
                        format!("{s:?}: expected d,theta"),
                    ))
                    .into());
                }
            }
        }
    };
    if a.level.is_some_and(|c| !c.is_finite()) {
        return Err(Error::Usage("--level must be a finite number".into()).into());
    }
    if !(a.tol > 0.0 && a.tol < 0.5 && a.dt > 0.0 && a.dt.is_finite()) {
        return Err(Error::Usage("--tol must be in (0, 0.5) and --dt positive".into()).into());
    }
    let dir = a
        .disturbance_direction
        .as_deref()
        .map(direction)
        .transpose()?;
    let setup = Setup::new(model.network.clone(), params, controller);
    let opts = Options {
        disturbance: !a.no_disturbance,
        disturbance_direction: dir,
        start,
        dt: a.dt,
        tol: a.tol,
        direct: !a.no_direct,
        level: a.level,
        claim: clfcert::certify::default_claim(controller.is_some()),
        ..Options::default()
    };
    let done = analyze(&setup, &opts);
    if let Some(path) = &a.certificate {
        let mut cert = clfcert::certificate::build(&model, &setup, &done.base);
        done.attach(&mut cert);
        clfcert::certificate::write_atomic(path, cert.to_json().as_bytes())?;
    }
    let out = done.analysis;
    if let Some(dir) = &a.plot {
        let files = plot::write(dir, &out, &setup.net)?;
        if !a.view.json {
            for f in files {
                println!("figure: {}", f.display());
            }
        }
    }
    if a.view.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{}", human(&out));
    }
    // Exit like certify on the conditions the figures rest on (decrease, beta_in < beta*).
    let v = Verdict::worst([out.decrease, out.roa_condition]);
    Ok(match v {
        Verdict::Certified if out.roa_certified => exit::OK,
        Verdict::Certified => exit::INCONCLUSIVE,
        other => other.exit_code(),
    })
}
