//! The vehicle file: speed, wheelbase, steering limit, the Lyapunov region and the path
//! curvature (docs/math.md, "Model"). Exactly these keys (`docs/formats.md`):
//!
//! ```toml
//! [vehicle]
//! speed = 0.5                        # m/s, number or [lo, hi], > 0
//! wheelbase = 0.3                    # m, number or [lo, hi], > 0
//! max_steer = 0.7853981633974483     # rad, 0 < max_steer < pi/2
//! [region]
//! r_in = 0.2                         # 0 <= r_in < r_out
//! r_out = 0.8
//! [path]
//! curvature = 0.0                    # 1/m, number or [lo, hi]; |curvature| * r_out < 1
//! [disturbance]                      # optional; absent = none
//! d = 0.01                           # m/s, bound on the lateral slip, >= 0
//! theta = 0.02                       # rad/s, bound on the yaw-rate error, >= 0
//! ```
//! Every number is the exact binary64 value written; intervals are closed.

use crate::error::InputError;
use clfcert_cert::{Disturbance, Footprint, ParamError, Params, Range};
use serde::Deserialize;
use std::path::Path;
use toml::Spanned;

/// A number or a `[lo, hi]` pair in the TOML file.
#[derive(Deserialize, Clone, Copy, Debug)]
#[serde(untagged, expecting = "expected a number or [lo, hi]")]
enum NumOrRange {
    Num(f64),
    Range([f64; 2]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileVehicle {
    speed: Spanned<NumOrRange>,
    wheelbase: Spanned<NumOrRange>,
    max_steer: Spanned<f64>,
    #[serde(default)]
    width: Option<Spanned<f64>>,
    #[serde(default)]
    front_overhang: Option<Spanned<f64>>,
    #[serde(default)]
    rear_overhang: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRegion {
    r_in: Spanned<f64>,
    r_out: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FilePath {
    curvature: Spanned<NumOrRange>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDisturbance {
    d: Spanned<f64>,
    theta: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileParams {
    vehicle: FileVehicle,
    region: FileRegion,
    path: FilePath,
    #[serde(default)]
    disturbance: Option<FileDisturbance>,
}

fn range_of(v: NumOrRange, field: &'static str) -> Result<Range, ParamError> {
    match v {
        NumOrRange::Num(x) => Range::checked(x, x, field),
        NumOrRange::Range([lo, hi]) => Range::checked(lo, hi, field),
    }
}

/// The vehicle file of these parameters (it loads back to the same numbers: binary64
/// values are written in their shortest round-trip form).
pub fn to_toml(p: &Params) -> String {
    let r = |x: &Range| {
        if x.is_point() {
            format!("{:?}", x.lo)
        } else {
            format!("[{:?}, {:?}]", x.lo, x.hi)
        }
    };
    let mut s = format!(
        "[vehicle]\nspeed = {}\nwheelbase = {}\nmax_steer = {:?}\n",
        r(&p.speed),
        r(&p.wheelbase),
        p.max_steer
    );
    if let Some(f) = &p.footprint {
        s += &format!(
            "width = {:?}\nfront_overhang = {:?}\nrear_overhang = {:?}\n",
            f.width, f.front_overhang, f.rear_overhang
        );
    }
    s += &format!(
        "\n[region]\nr_in = {:?}\nr_out = {:?}\n\n[path]\ncurvature = {}\n",
        p.r_in,
        p.r_out,
        r(&p.curvature)
    );
    if let Some(w) = &p.disturbance {
        s += &format!("\n[disturbance]\nd = {:?}\ntheta = {:?}\n", w.d, w.theta);
    }
    s
}

/// Parses a vehicle file's text; `path` names it in messages.
pub fn parse_vehicle(path: &Path, text: &str) -> Result<Params, InputError> {
    let text = crate::error::strip_bom(text);
    let f: FileParams = toml::from_str(text).map_err(|e| {
        let at = e
            .span()
            .map(|s| format!("line {}", crate::error::line_of(text, s.start)));
        InputError::new(path, at, crate::error::toml_message(text, &e))
    })?;
    let line = |s: std::ops::Range<usize>| crate::error::line_of(text, s.start);
    let spans = [
        ("vehicle.speed", line(f.vehicle.speed.span())),
        ("vehicle.wheelbase", line(f.vehicle.wheelbase.span())),
        ("vehicle.max_steer", line(f.vehicle.max_steer.span())),
        ("region.r_in", line(f.region.r_in.span())),
        ("region.r_out", line(f.region.r_out.span())),
        ("path.curvature", line(f.path.curvature.span())),
    ];
    let dist_spans = f.disturbance.as_ref().map(|w| {
        [
            ("disturbance.d", line(w.d.span())),
            ("disturbance.theta", line(w.theta.span())),
        ]
    });
    let spans: Vec<(&str, usize)> = spans
        .into_iter()
        .chain(dist_spans.into_iter().flatten())
        .collect();
    let wrap = |e: ParamError| {
        let l = spans.iter().find(|(n, _)| *n == e.field).map(|(_, l)| *l);
        let at = match l {
            Some(l) => format!("line {l}: {}", e.field),
            None => e.field.to_string(),
        };
        InputError::at(path, at, e.problem)
    };
    let fp = &f.vehicle;
    let footprint = match (&fp.width, &fp.front_overhang, &fp.rear_overhang) {
        (None, None, None) => None,
        (Some(w), Some(fo), Some(ro)) => {
            for (v, name) in [
                (w, "vehicle.width"),
                (fo, "vehicle.front_overhang"),
                (ro, "vehicle.rear_overhang"),
            ] {
                let x = *v.get_ref();
                if !(x.is_finite() && x >= 0.0) {
                    let l = crate::error::line_of(text, v.span().start);
                    return Err(InputError::at(
                        path,
                        format!("line {l}: {name}"),
                        format!("must be a finite length >= 0 m, got {x}"),
                    ));
                }
            }
            Some(Footprint {
                width: *w.get_ref(),
                front_overhang: *fo.get_ref(),
                rear_overhang: *ro.get_ref(),
            })
        }
        _ => {
            return Err(InputError::at(
                path,
                "vehicle",
                "give all of width, front_overhang and rear_overhang, or none (the car is then a point)",
            ));
        }
    };
    let disturbance = f
        .disturbance
        .as_ref()
        // Only (0, 0) is folded into none; a negative or NaN bound is kept for validation.
        .and_then(|w| Disturbance::nonzero(*w.d.get_ref(), *w.theta.get_ref()));
    let p = Params {
        footprint,
        disturbance,
        speed: range_of(*f.vehicle.speed.get_ref(), "vehicle.speed").map_err(wrap)?,
        wheelbase: range_of(*f.vehicle.wheelbase.get_ref(), "vehicle.wheelbase").map_err(wrap)?,
        max_steer: *f.vehicle.max_steer.get_ref(),
        r_in: *f.region.r_in.get_ref(),
        r_out: *f.region.r_out.get_ref(),
        curvature: range_of(*f.path.curvature.get_ref(), "path.curvature").map_err(wrap)?,
    };
    p.validated().map_err(wrap)
}

/// Reads and validates a vehicle file.
pub fn load_vehicle(path: &Path) -> Result<Params, InputError> {
    let text = crate::source::read_text(path)?;
    parse_vehicle(path, &text)
}

/// Parses a command-line value `x` or `lo,hi` into a range.
pub fn parse_range_arg(s: &str) -> Result<Range, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let num = |t: &str| {
        t.parse::<f64>()
            .map_err(|_| format!("{t:?} is not a number"))
    };
    match parts.as_slice() {
        [x] => Ok(Range::point(num(x)?)),
        [lo, hi] => Ok(Range {
            lo: num(lo)?,
            hi: num(hi)?,
        }),
        _ => Err(format!("{s:?}: expected a number or lo,hi")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER: &str = "[vehicle]\nspeed = 0.5\nwheelbase = 0.3\nmax_steer = 0.7853981633974483\n\
                         [region]\nr_in = 0.2\nr_out = 0.8\n[path]\ncurvature = 0.0\n";

    fn err(text: &str) -> String {
        parse_vehicle(Path::new("v.toml"), text)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn reads_the_paper_car() {
        let p = parse_vehicle(Path::new("v.toml"), PAPER).unwrap();
        assert_eq!(p.speed, Range::point(0.5));
        assert_eq!(p.curvature, Range::point(0.0));
        let with_ranges = PAPER
            .replace("speed = 0.5", "speed = [0.4, 0.6]")
            .replace("curvature = 0.0", "curvature = [-0.4, 0.4]");
        let q = parse_vehicle(Path::new("v.toml"), &with_ranges).unwrap();
        assert_eq!(q.speed, Range { lo: 0.4, hi: 0.6 });
        assert_ne!(p.sha256(), q.sha256());
    }

    #[test]
    fn bad_values_name_the_field_and_line() {
        let cases = [
            (
                PAPER.replace("speed = 0.5", "speed = -1.0"),
                "line 2: vehicle.speed",
            ),
            (
                PAPER.replace("speed = 0.5", "speed = [0.6, 0.4]"),
                "lo > hi",
            ),
            (
                PAPER.replace("wheelbase = 0.3", "wheelbase = 0"),
                "vehicle.wheelbase",
            ),
            (
                PAPER.replace("max_steer = 0.7853981633974483", "max_steer = 1.6"),
                "vehicle.max_steer",
            ),
            (PAPER.replace("r_in = 0.2", "r_in = 0.9"), "region.r_out"),
            (PAPER.replace("r_in = 0.2", "r_in = -0.1"), "region.r_in"),
            (
                PAPER.replace("curvature = 0.0", "curvature = 1.25"),
                "path.curvature",
            ),
            (
                PAPER.replace("curvature = 0.0", "curvature = nan"),
                "path.curvature",
            ),
            (PAPER.replace("speed = 0.5", "speed = inf"), "finite"),
            (PAPER.replace("speed = 0.5", "sped = 0.5"), "sped"),
            (PAPER.replace("[path]\ncurvature = 0.0\n", ""), "path"),
            (PAPER.replace("r_out = 0.8", "r_out = \"0.8\""), "line 7"),
            // Regression (issue 15): "duplicate key" did not say which.
            (
                PAPER.replace("speed = 0.5", "speed = 0.5\nspeed = 0.6"),
                "line 3: duplicate key `speed`",
            ),
            (
                PAPER.replace("speed = 0.5", "speed = \"fast\""),
                "expected a number or [lo, hi]",
            ),
        ];
        for (text, want) in cases {
            let m = err(&text);
            assert!(
                m.starts_with("v.toml: ") && m.contains(want),
                "want {want:?} in {m}"
            );
        }
    }

    #[test]
    fn range_arguments() {
        assert_eq!(parse_range_arg("0.5").unwrap(), Range::point(0.5));
        assert_eq!(
            parse_range_arg("-0.4, 0.4").unwrap(),
            Range { lo: -0.4, hi: 0.4 }
        );
        assert!(parse_range_arg("a").is_err());
        assert!(parse_range_arg("1,2,3").is_err());
    }
}
