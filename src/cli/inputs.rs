//! The inputs every proving command takes: a model, a vehicle file and overrides.

use clap::Args as ClapArgs;
use clfcert::error::Error;
use clfcert_cert::{LinearController, Params, Range};
use clfcert_input::error::InputError;
use clfcert_input::model::{Model, load_model};
use clfcert_input::vehicle::{load_vehicle, parse_range_arg};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Flags that override single values of the vehicle file. A value is a number or `lo,hi`.
#[derive(ClapArgs, Clone, Debug, Default)]
pub struct Overrides {
    /// Speed v in m/s (number or lo,hi).
    #[arg(long, value_name = "V")]
    pub speed: Option<String>,
    /// Wheelbase L in m (number or lo,hi).
    #[arg(long, value_name = "L")]
    pub wheelbase: Option<String>,
    /// Steering limit u_max in rad.
    #[arg(long, value_name = "RAD")]
    pub max_steer: Option<f64>,
    /// Inner radius of the Lyapunov region.
    #[arg(long, value_name = "R")]
    pub r_in: Option<f64>,
    /// Outer radius of the Lyapunov region.
    #[arg(long, value_name = "R")]
    pub r_out: Option<f64>,
    /// Path curvature in 1/m (number or lo,hi; negative values as written, e.g. -0.4,0.4).
    #[arg(long, value_name = "K", allow_hyphen_values = true)]
    pub curvature: Option<String>,
    /// Linear controller gains u = k1 d_e + k2 theta_e (overrides the model file's).
    #[arg(
        long,
        value_name = "K1,K2",
        allow_hyphen_values = true,
        conflicts_with = "no_controller"
    )]
    pub controller: Option<String>,
    /// Ignore the controller stored in the model file.
    #[arg(long)]
    pub no_controller: bool,
}

impl Overrides {
    /// The flags again, as a command line states them (for the re-check command a report
    /// prints).
    pub fn args(&self) -> Vec<String> {
        let mut v = Vec::new();
        let mut flag = |name: &str, value: Option<String>| {
            if let Some(x) = value {
                v.push(format!("--{name}={x}"));
            }
        };
        flag("speed", self.speed.clone());
        flag("wheelbase", self.wheelbase.clone());
        flag("max-steer", self.max_steer.map(|x| x.to_string()));
        flag("r-in", self.r_in.map(|x| x.to_string()));
        flag("r-out", self.r_out.map(|x| x.to_string()));
        flag("curvature", self.curvature.clone());
        flag("controller", self.controller.clone());
        if self.no_controller {
            v.push("--no-controller".into());
        }
        v
    }
}

#[derive(ClapArgs, Clone, Debug)]
pub struct Inputs {
    /// The vehicle file (TOML: [vehicle], [region], [path]).
    #[arg(long, value_name = "FILE")]
    pub vehicle: PathBuf,
    #[command(flatten)]
    pub overrides: Overrides,
}

fn flag_error(flag: &str, problem: impl Into<String>) -> Error {
    Error::Input(InputError::at(Path::new("command line"), flag, problem))
}

fn range(flag: &str, s: &Option<String>) -> Result<Option<Range>, Error> {
    s.as_deref()
        .map(|s| parse_range_arg(s).map_err(|e| flag_error(flag, e)))
        .transpose()
}

/// The parameters: the vehicle file with the overrides applied, validated.
pub fn params(inputs: &Inputs) -> Result<Params, Error> {
    let mut p = load_vehicle(&inputs.vehicle)?;
    let o = &inputs.overrides;
    let any = o.speed.is_some()
        || o.wheelbase.is_some()
        || o.max_steer.is_some()
        || o.r_in.is_some()
        || o.r_out.is_some()
        || o.curvature.is_some();
    if let Some(r) = range("--speed", &o.speed)? {
        p.speed = r;
    }
    if let Some(r) = range("--wheelbase", &o.wheelbase)? {
        p.wheelbase = r;
    }
    if let Some(r) = range("--curvature", &o.curvature)? {
        p.curvature = r;
    }
    if let Some(x) = o.max_steer {
        p.max_steer = x;
    }
    if let Some(x) = o.r_in {
        p.r_in = x;
    }
    if let Some(x) = o.r_out {
        p.r_out = x;
    }
    if !any {
        return Ok(p);
    }
    p.validated().map_err(|e| {
        let flag = match e.field {
            "vehicle.speed" => "--speed",
            "vehicle.wheelbase" => "--wheelbase",
            "vehicle.max_steer" => "--max-steer",
            "region.r_in" => "--r-in",
            "region.r_out" => "--r-out",
            _ => "--curvature",
        };
        flag_error(
            &format!("{flag} (with {})", inputs.vehicle.display()),
            e.problem,
        )
    })
}

/// The controller to use: the flag, else the model's, unless `--no-controller`.
pub fn controller(model: &Model, o: &Overrides) -> Result<Option<LinearController>, Error> {
    if o.no_controller {
        return Ok(None);
    }
    match &o.controller {
        Some(s) => {
            let parts: Vec<f64> = s
                .split(',')
                .map(|t| {
                    t.trim()
                        .parse::<f64>()
                        .map_err(|_| flag_error("--controller", format!("{t:?} is not a number")))
                })
                .collect::<Result<_, _>>()?;
            match parts.as_slice() {
                [a, b] if a.is_finite() && b.is_finite() => {
                    Ok(Some(LinearController { k: [*a, *b] }))
                }
                _ => Err(flag_error(
                    "--controller",
                    "expected two finite gains k1,k2",
                )),
            }
        }
        None => Ok(model.controller),
    }
}

/// The deadline of `--timeout SECONDS` (every command's: `clfcert::bnb::deadline_in`).
pub fn deadline(timeout: Option<f64>) -> Result<Option<Instant>, Error> {
    clfcert::bnb::deadline_in(timeout).map_err(|e| Error::Usage(format!("--timeout: {e}")))
}

pub fn model(path: &Path) -> Result<Model, Error> {
    Ok(load_model(path)?)
}
