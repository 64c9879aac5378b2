//! Path files (`docs/formats.md`, "Paths"): a TOML path of segments and obstacles, CSV
//! waypoints (x, y) turned into a C² spline, and the F1TENTH race-track CSV
//! (`# x_m, y_m, w_tr_right_m, w_tr_left_m`, a closed centre line with half-widths).

use super::{Kind, Obstacle, Path, Pose, Segment, spline};
use crate::error::{InputError, line_of};
use clfcert_cert::sha256_hex;
use serde::Deserialize;
use std::path::Path as FsPath;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FilePose {
    x: f64,
    y: f64,
    heading: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "snake_case")]
enum FileSegment {
    Line { length: f64 },
    Arc { radius: f64, angle: f64 },
    Clothoid { k0: f64, k1: f64, length: f64 },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "snake_case")]
enum FileObstacle {
    Circle { center: [f64; 2], radius: f64 },
    Polygon { vertices: Vec<[f64; 2]> },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FilePath {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    description: Option<String>,
    start: FilePose,
    /// The car's start pose, when it is not the path's.
    #[serde(default)]
    car: Option<FilePose>,
    /// Demand that the path returns to its start (a lap).
    #[serde(default)]
    closed: bool,
    segment: Vec<Spanned<FileSegment>>,
    #[serde(default)]
    obstacle: Vec<Spanned<FileObstacle>>,
}

/// A parsed path file: the path and, if the file gives one, the car's start pose.
pub struct Loaded {
    pub path: Path,
    pub car: Option<Pose>,
}

fn finite(x: f64) -> bool {
    x.is_finite()
}

/// Plausible ranges for a car's path (a unit mistake — millimetres for metres, degrees for
/// radians — lands outside them): coordinates within 1000 km, segments up to 100 km,
/// curvatures up to 100 1/m (radius ≥ 1 cm), arc radii up to 1000 km (a larger one is a
/// line), angles up to 100 rad.
const MAX_COORD: f64 = 1e6;
const MAX_RADIUS: f64 = 1e6;
const MAX_LENGTH: f64 = 1e5;
const MAX_CURVATURE: f64 = 100.0;
const MAX_ANGLE: f64 = 100.0;
/// Clothoids (transition curves) up to 1 km: their positions are integrated numerically.
const MAX_CLOTHOID: f64 = 1000.0;
/// The input limits of a path (docs/formats.md, "Limits"): beyond them a file is refused
/// with a message naming the limit, so no mission runs unboundedly long.
pub const MAX_POINTS: usize = 100_000;
pub const MAX_SEGMENTS: usize = 100_000;
pub const MAX_OBSTACLES: usize = 1_000;
pub const MAX_PATH_LENGTH: f64 = 20_000.0;

/// Checks that a polygon is convex with ≥ 3 vertices; returns it counter-clockwise.
fn convex(v: &[[f64; 2]]) -> Result<Vec<[f64; 2]>, String> {
    if v.len() < 3 {
        return Err(format!(
            "a polygon needs at least 3 vertices, got {}",
            v.len()
        ));
    }
    if v.iter().any(|p| !finite(p[0]) || !finite(p[1])) {
        return Err("non-finite vertex".into());
    }
    let n = v.len();
    let cross = |i: usize| {
        let (a, b, c) = (v[i], v[(i + 1) % n], v[(i + 2) % n]);
        (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
    };
    let signs: Vec<f64> = (0..n).map(cross).collect();
    let pos = signs.iter().all(|&s| s > 0.0);
    let neg = signs.iter().all(|&s| s < 0.0);
    if !(pos || neg) {
        return Err("the polygon is not strictly convex (clfcert checks convex obstacles; split a concave one)".into());
    }
    let mut out = v.to_vec();
    if neg {
        out.reverse();
    }
    Ok(out)
}

fn obstacle(o: &FileObstacle) -> Result<Obstacle, String> {
    match o {
        FileObstacle::Circle { center, radius } => {
            if !(finite(center[0]) && finite(center[1])) {
                return Err("non-finite centre".into());
            }
            if !(*radius > 0.0 && radius.is_finite()) {
                return Err(format!("radius must be > 0 m, got {radius}"));
            }
            Ok(Obstacle::Circle {
                center: *center,
                radius: *radius,
            })
        }
        FileObstacle::Polygon { vertices } => Ok(Obstacle::Polygon {
            vertices: convex(vertices)?,
        }),
    }
}

fn pose(p: &FilePose) -> Result<Pose, String> {
    if !(finite(p.x) && finite(p.y) && finite(p.heading)) {
        return Err("non-finite pose".into());
    }
    if p.x.abs() > MAX_COORD || p.y.abs() > MAX_COORD || p.heading.abs() > MAX_ANGLE {
        return Err(format!(
            "out of range: |x|, |y| <= {MAX_COORD} m and |heading| <= {MAX_ANGLE} rad (radians, not degrees)"
        ));
    }
    Ok(Pose {
        x: p.x,
        y: p.y,
        heading: p.heading,
    })
}

/// Chains segments from `start`.
fn chain(start: Pose, kinds: Vec<(Kind, f64, String)>) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::new();
    let (mut pose, mut s0) = (start, 0.0);
    for (kind, length, origin) in kinds {
        let seg = Segment {
            kind,
            start: pose,
            s0,
            length,
            origin,
        };
        pose = seg.end();
        s0 += length;
        out.push(seg);
    }
    out
}

fn closes(path: &Path) -> bool {
    let end = path.segments.last().expect("segments").end();
    let gap = (end.x - path.start.x).hypot(end.y - path.start.y);
    let turn = super::wrap(end.heading - path.start.heading).abs();
    gap <= 1e-6 * (1.0 + path.length()) && turn <= 1e-6
}

/// Parses a TOML path.
pub fn parse_toml(file: &FsPath, raw: &str) -> Result<Loaded, InputError> {
    let text = crate::error::strip_bom(raw);
    let f: FilePath = toml::from_str(text).map_err(|e| {
        let at = e.span().map(|s| format!("line {}", line_of(text, s.start)));
        InputError::new(file, at, crate::error::toml_message(text, &e))
    })?;
    let _ = f.description;
    let at = |span: std::ops::Range<usize>| format!("line {}", line_of(text, span.start));
    let start = pose(&f.start).map_err(|e| InputError::at(file, "start", e))?;
    let car = f
        .car
        .as_ref()
        .map(pose)
        .transpose()
        .map_err(|e| InputError::at(file, "car", e))?;
    if f.segment.is_empty() {
        return Err(InputError::at(file, "segment", "the path has no segments"));
    }
    if f.segment.len() > MAX_SEGMENTS {
        return Err(InputError::at(
            file,
            "segment",
            format!(
                "{} segments: at most {MAX_SEGMENTS} are accepted",
                f.segment.len()
            ),
        ));
    }
    if f.obstacle.len() > MAX_OBSTACLES {
        return Err(InputError::at(
            file,
            "obstacle",
            format!(
                "{} obstacles: at most {MAX_OBSTACLES} are accepted",
                f.obstacle.len()
            ),
        ));
    }
    let mut kinds = Vec::new();
    for (i, s) in f.segment.iter().enumerate() {
        let where_ = format!("{}: segment {}", at(s.span()), i + 1);
        let bad = |m: String| InputError::at(file, where_.clone(), m);
        let (kind, length) = match *s.get_ref() {
            FileSegment::Line { length } => (Kind::Line, length),
            FileSegment::Arc { radius, angle } => {
                if !(radius.abs() >= 1.0 / MAX_CURVATURE && radius.abs() <= MAX_RADIUS) {
                    return Err(bad(format!(
                        "radius must satisfy {} m <= |radius| <= {MAX_RADIUS} m (signed: > 0 turns left; a larger radius is a line), got {radius}",
                        1.0 / MAX_CURVATURE
                    )));
                }
                if !(angle > 0.0 && angle <= MAX_ANGLE) {
                    return Err(bad(format!(
                        "angle must be in (0, {MAX_ANGLE}] rad (the turn's direction is the radius' sign), got {angle}"
                    )));
                }
                (Kind::Arc { radius }, radius.abs() * angle)
            }
            FileSegment::Clothoid { k0, k1, length } => {
                if length > MAX_CLOTHOID {
                    return Err(bad(format!(
                        "a clothoid is a transition: length must be <= {MAX_CLOTHOID} m, got {length}"
                    )));
                }
                if !(k0.abs() <= MAX_CURVATURE && k1.abs() <= MAX_CURVATURE) {
                    return Err(bad(format!(
                        "curvatures k0, k1 must be finite with |k| <= {MAX_CURVATURE} 1/m, got {k0}, {k1}"
                    )));
                }
                (Kind::Clothoid { k0, k1 }, length)
            }
        };
        if !(length > 1e-6 && length <= MAX_LENGTH) {
            return Err(bad(format!(
                "length must be in (1e-6, {MAX_LENGTH}] m, got {length}"
            )));
        }
        kinds.push((kind, length, where_.clone()));
    }
    let mut obstacles = Vec::new();
    for (i, o) in f.obstacle.iter().enumerate() {
        obstacles.push(obstacle(o.get_ref()).map_err(|e| {
            InputError::at(file, format!("{}: obstacle {}", at(o.span()), i + 1), e)
        })?);
    }
    let segments = chain(start, kinds);
    let mut path = Path {
        name: f.name.unwrap_or_else(|| {
            file.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        }),
        file: file.to_path_buf(),
        sha256: sha256_hex(raw.as_bytes()),
        segments,
        start,
        closed: false,
        obstacles,
        corridor: None,
    };
    let closed = closes(&path);
    if f.closed && !closed {
        let end = path.segments.last().expect("segments").end();
        return Err(InputError::at(
            file,
            "closed",
            format!(
                "the path is declared closed but ends at ({}, {}, heading {}), not at its start",
                end.x, end.y, end.heading
            ),
        ));
    }
    path.closed = closed;
    too_long(file, &path)?;
    super::simple::check_simple(&path).map_err(|e| InputError::whole(file, e))?;
    Ok(Loaded { path, car })
}

/// The columns a CSV header may name, each with its accepted spellings, in the order the
/// reader uses: x, y, then the right and left half-widths of a track.
const COLUMNS: [&[&str]; 4] = [
    &["x", "x_m"],
    &["y", "y_m"],
    &["w_tr_right_m", "w_tr_right"],
    &["w_tr_left_m", "w_tr_left"],
];

/// The column order a header line states: for each of x, y (and the two widths) the index of
/// its column in the file. `None` when the line names no known column (a comment).
fn header(line: &str) -> Result<Option<Vec<usize>>, String> {
    let names: Vec<String> = line
        .trim_start_matches('#')
        .split(',')
        .map(|n| n.trim().to_ascii_lowercase())
        .collect();
    let known = |n: &str| COLUMNS.iter().position(|c| c.contains(&n));
    if !names.iter().any(|n| known(n).is_some()) {
        return Ok(None);
    }
    let want = if names.len() == 4 { 4 } else { 2 };
    let expect = "a header names the columns x, y (or x_m, y_m), and for a track also \
                  w_tr_right_m, w_tr_left_m, in any order";
    if names.len() != want {
        return Err(format!("{expect}; got {} columns", names.len()));
    }
    let mut order = vec![usize::MAX; want];
    for (i, n) in names.iter().enumerate() {
        match known(n) {
            Some(c) if c < want && order[c] == usize::MAX => order[c] = i,
            Some(_) => return Err(format!("{expect}; {n:?} is named twice or does not fit")),
            None => return Err(format!("{expect}; {n:?} is not one of them")),
        }
    }
    Ok(Some(order))
}

/// Parses a CSV of waypoints `x,y` or an F1TENTH track `x_m, y_m, w_tr_right_m, w_tr_left_m`
/// (columns read by the header's names when it has them, in any order).
pub fn parse_csv(file: &FsPath, raw: &str) -> Result<Loaded, InputError> {
    let text = crate::error::strip_bom(raw);
    let mut pts: Vec<[f64; 2]> = Vec::new();
    let mut widths: Vec<(f64, f64)> = Vec::new();
    let mut track = false;
    let mut order: Option<Vec<usize>> = None;
    for (i, line) in text.lines().enumerate() {
        let ln = i + 1;
        let l = line.trim();
        if l.is_empty() {
            continue;
        }
        let first = pts.is_empty() && order.is_none();
        let is_comment = l.starts_with('#');
        let cols: Vec<&str> = l.split(',').map(str::trim).collect();
        let nums: Result<Vec<f64>, _> = cols.iter().map(|c| c.parse::<f64>()).collect();
        if is_comment || (nums.is_err() && first && ln == 1) {
            // A header (before the first row), else a comment.
            if first {
                order = header(l).map_err(|e| InputError::at(file, format!("line {ln}"), e))?;
                track = order.as_ref().is_some_and(|o| o.len() == 4)
                    || (is_comment && l.contains("w_tr_right"));
            }
            continue;
        }
        let nums = match nums {
            Ok(n) => match &order {
                Some(o) if n.len() == o.len() => o.iter().map(|&k| n[k]).collect(),
                _ => n,
            },
            Err(_) => {
                return Err(InputError::at(
                    file,
                    format!("line {ln}"),
                    format!("{l:?} is not a row of numbers"),
                ));
            }
        };
        let want = if track { 4 } else { 2 };
        // Four columns switch a waypoint file to a track; otherwise the count must match.
        if nums.len() != want && (track || nums.len() != 4) {
            return Err(InputError::at(
                file,
                format!("line {ln}"),
                format!("expected {want} columns, got {}", nums.len()),
            ));
        }
        if nums.iter().any(|x| !x.is_finite()) {
            return Err(InputError::at(
                file,
                format!("line {ln}"),
                "non-finite number",
            ));
        }
        if nums.iter().any(|x| x.abs() > MAX_COORD) {
            return Err(InputError::at(
                file,
                format!("line {ln}"),
                format!("out of range: coordinates and widths within {MAX_COORD} m"),
            ));
        }
        if nums.len() == 4 {
            track = true;
            if nums[2] < 0.0 || nums[3] < 0.0 {
                return Err(InputError::at(
                    file,
                    format!("line {ln}"),
                    "track half-widths must be >= 0 m",
                ));
            }
            widths.push((nums[2], nums[3]));
        }
        if let Some(p) = pts.last() {
            if (p[0] - nums[0]).hypot(p[1] - nums[1]) < 1e-9 {
                return Err(InputError::at(
                    file,
                    format!("line {ln}"),
                    "repeats the previous point (a zero-length span)",
                ));
            }
        }
        pts.push([nums[0], nums[1]]);
        if pts.len() > MAX_POINTS {
            return Err(InputError::at(
                file,
                format!("line {ln}"),
                format!("more than {MAX_POINTS} points: at most {MAX_POINTS} are accepted"),
            ));
        }
    }
    if pts.len() < 3 {
        return Err(InputError::whole(
            file,
            format!("needs at least 3 points, got {}", pts.len()),
        ));
    }
    // A track is a closed loop; waypoints are closed when the last point repeats the first.
    let first_last = (pts[0][0] - pts[pts.len() - 1][0]).hypot(pts[0][1] - pts[pts.len() - 1][1]);
    let closed = track || first_last < 1e-9;
    if first_last < 1e-9 {
        pts.pop();
        if track {
            widths.pop();
        }
    }
    let spans = spline::fit(&pts, closed);
    let mut kinds = Vec::new();
    for (i, (x, y)) in spans.into_iter().enumerate() {
        // The span's nominal length: a 64-point midpoint rule on the speed (it only scales
        // the parameter; every bound uses the pieces' own rigorous lengths).
        let speed = |t: f64| {
            let dx = x[1] + t * (2.0 * x[2] + 3.0 * t * x[3]);
            let dy = y[1] + t * (2.0 * y[2] + 3.0 * t * y[3]);
            dx.hypot(dy)
        };
        let len: f64 = (0..64).map(|k| speed((k as f64 + 0.5) / 64.0) / 64.0).sum();
        kinds.push((Kind::Cubic { x, y }, len, format!("point {}", i + 1)));
    }
    // Chain the cubic spans (their poses are their own; the chain only sets s0).
    let mut segments = Vec::new();
    let mut s0 = 0.0;
    for (kind, length, origin) in kinds {
        let mut seg = Segment {
            kind,
            start: Pose {
                x: 0.0,
                y: 0.0,
                heading: 0.0,
            },
            s0,
            length,
            origin,
        };
        seg.start = seg.pose(0.0);
        s0 += length;
        segments.push(seg);
    }
    let start = segments[0].start;
    let mut corridor = None;
    if track {
        let mut w = widths.clone();
        w.push(widths[0]);
        corridor = Some(w);
    }
    let path = Path {
        name: file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        file: file.to_path_buf(),
        sha256: sha256_hex(raw.as_bytes()),
        segments,
        start,
        closed,
        obstacles: vec![],
        corridor,
    };
    too_long(file, &path)?;
    super::simple::check_simple(&path).map_err(|e| InputError::whole(file, e))?;
    Ok(Loaded { path, car: None })
}

/// Refuses a path longer than [`MAX_PATH_LENGTH`].
fn too_long(file: &FsPath, path: &Path) -> Result<(), InputError> {
    let len = path.length();
    if len > MAX_PATH_LENGTH {
        return Err(InputError::whole(
            file,
            format!("the path is {len:.0} m long: at most {MAX_PATH_LENGTH} m are accepted"),
        ));
    }
    Ok(())
}

/// Reads a path file (TOML, or CSV by extension).
pub fn load(file: &FsPath) -> Result<Loaded, InputError> {
    parse(file, &crate::source::read_text(file)?)
}

/// A path file's text, read from `file` already (the format by its extension, else by
/// content, as [`load`]).
pub fn parse(file: &FsPath, text: &str) -> Result<Loaded, InputError> {
    match file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("csv") => parse_csv(file, text),
        Some(_) => parse_toml(file, text),
        // Standard input, or a file without an extension: by content.
        None if looks_like_csv(text) => parse_csv(file, text),
        None => parse_toml(file, text),
    }
}

/// True when the first line that is not blank is a row or header of comma-separated values
/// rather than TOML (no `=`, not a `[table]`).
fn looks_like_csv(text: &str) -> bool {
    let first = crate::error::strip_bom(text)
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .unwrap_or("");
    first.contains(',') && !first.contains('=') && !first.starts_with('[')
}
