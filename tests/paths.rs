//! Paths: projection and curvature on analytic paths, the rigour of the piece bounds, exact
//! obstacle geometry at the funnel's edge, and path files (good and bad).
mod common;

use clfcert_core::path::geometry::{Cell, segment_distance_lb};
use clfcert_input::path::files::{parse_csv, parse_toml};
use clfcert_input::path::{Obstacle, Path};
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};
use std::path::Path as FsPath;

fn toml(text: &str) -> Path {
    parse_toml(FsPath::new("test.toml"), text).unwrap().path
}

fn line(len: f64) -> Path {
    toml(&format!(
        "[start]\nx = 0.0\ny = 0.0\nheading = 0.0\n[[segment]]\ntype = \"line\"\nlength = {len}\n"
    ))
}

/// A counter-clockwise arc of radius r about the origin from (r, 0), of angle `angle`.
fn arc(r: f64, angle: f64) -> Path {
    toml(&format!(
        "[start]\nx = {r}\ny = 0.0\nheading = {FRAC_PI_2}\n[[segment]]\ntype = \"arc\"\nradius = {r}\nangle = {angle}\n"
    ))
}

#[test]
fn projection_onto_a_line_gives_the_signed_offset_and_heading_error() {
    let p = line(10.0);
    let pr = p.project([4.0, 0.3], 0.1);
    assert!((pr.s - 4.0).abs() < 1e-9 && (pr.state[0] - 0.3).abs() < 1e-12);
    assert!((pr.state[1] - 0.1).abs() < 1e-12 && !pr.at_end);
    // To the right: d < 0; heading wrapped to (-pi, pi].
    let pr = p.project([7.0, -0.25], -0.2 + 2.0 * PI);
    assert!((pr.state[0] + 0.25).abs() < 1e-12 && (pr.state[1] + 0.2).abs() < 1e-12);
    // Behind the start and past the end of an open path.
    assert!(p.project([-0.5, 0.0], 0.0).at_end);
    assert!(p.project([10.5, 0.1], 0.0).at_end);
    // Exactly abeam of the start is on the path's normal line: not beyond it.
    assert!(!p.project([0.0, 0.3], 0.0).at_end);
}

#[test]
fn projection_onto_arcs_follows_the_sign_conventions() {
    // Left turn (kappa > 0): a point inside the circle is to the left (d > 0).
    let p = arc(4.0, PI);
    let phi: f64 = 0.5;
    let q = [3.7 * phi.cos(), 3.7 * phi.sin()];
    let tangent = phi + FRAC_PI_2;
    let pr = p.project(q, tangent + 0.05);
    assert!((pr.s - 4.0 * phi).abs() < 1e-7, "{pr:?}");
    assert!((pr.state[0] - 0.3).abs() < 1e-9, "{pr:?}");
    assert!((pr.state[1] - 0.05).abs() < 1e-7 && (pr.kappa - 0.25).abs() < 1e-15);
    // Right turn: radius < 0, kappa < 0; a point outside the circle is to the left.
    let p = toml(
        "[start]\nx = 0.0\ny = 0.0\nheading = 0.0\n[[segment]]\ntype = \"arc\"\nradius = -2.0\nangle = 1.0\n",
    );
    // Centre (0, -2); the point at angle 0.4 from the top, at radius 2.2 (outside).
    let a: f64 = 0.4;
    let q = [2.2 * a.sin(), -2.0 + 2.2 * a.cos()];
    let pr = p.project(q, -a);
    assert!(
        (pr.state[0] - 0.2).abs() < 1e-9 && pr.state[1].abs() < 1e-7,
        "{pr:?}"
    );
    assert!((pr.kappa + 0.5).abs() < 1e-15 && (pr.s - 2.0 * a).abs() < 1e-7);
}

#[test]
fn clothoid_positions_and_curvature_match_an_independent_integration() {
    let p = toml(
        "[start]\nx = 1.0\ny = 2.0\nheading = 0.3\n[[segment]]\ntype = \"clothoid\"\nk0 = -0.2\nk1 = 0.6\nlength = 5.0\n",
    );
    // Midpoint rule with 2e6 steps (error ~1e-12 m).
    let n = 2_000_000;
    let h = 5.0 / n as f64;
    let (mut x, mut y) = (1.0f64, 2.0f64);
    for i in 0..n {
        let s = (i as f64 + 0.5) * h;
        let th = 0.3 - 0.2 * s + 0.5 * (0.8 / 5.0) * s * s;
        x += h * th.cos();
        y += h * th.sin();
    }
    let end = p.segments[0].end();
    assert!(
        (end.x - x).abs() < 1e-8 && (end.y - y).abs() < 1e-8,
        "{end:?} vs ({x}, {y})"
    );
    let th_end = 0.3 - 0.2 * 5.0 + 0.5 * 0.16 * 25.0;
    assert!((end.heading - th_end).abs() < 1e-12);
    // Every piece's curvature enclosure holds the exact linear curvature of its span.
    for q in clfcert_core::path::pieces(&p) {
        for t in [0.0, 0.5, 1.0] {
            let s = q.s[0] + t * (q.s[1] - q.s[0]);
            let k = -0.2 + 0.16 * s;
            assert!(q.kappa.lo <= k && k <= q.kappa.hi && k.abs() <= q.kappa_mag);
        }
    }
}

/// The spline's pieces enclose its curvature everywhere (dense sampling of the exact
/// cubic's curvature), and bound each piece's arc length from above.
#[test]
fn spline_curvature_bounds_hold_under_dense_sampling() {
    let mut csv = String::from("x,y\n");
    for i in 0..12 {
        let x = i as f64 * 0.8;
        csv += &format!("{x},{}\n", 1.2 * (x / 1.7).sin());
    }
    let p = parse_csv(FsPath::new("w.csv"), &csv).unwrap().path;
    let mut worst = 0.0f64;
    let starts = clfcert_core::path::truth::starts(&p);
    for (i, seg) in p.segments.iter().enumerate() {
        let pieces = clfcert_core::path::pieces::segment_pieces(seg, &starts[i], i);
        for q in &pieces {
            let (u0, u1) = (q.s[0] - seg.s0, q.s[1] - seg.s0);
            let mut len = 0.0;
            let m = 200;
            let mut prev = seg.pose(u0);
            for k in 0..=m {
                let u = u0 + (u1 - u0) * k as f64 / m as f64;
                let k_here = seg.curvature(u);
                assert!(
                    q.kappa.lo <= k_here && k_here <= q.kappa.hi,
                    "kappa {k_here} outside {:?}",
                    q.kappa
                );
                worst = worst.max(k_here.abs());
                let pose = seg.pose(u);
                len += (pose.x - prev.x).hypot(pose.y - prev.y);
                prev = pose;
            }
            assert!(len <= q.len, "polyline length {len} > bound {}", q.len);
        }
    }
    // The analytic curvature of 1.2 sin(x/1.7) peaks at 1.2/1.7^2 = 0.415.
    assert!(worst > 0.3 && worst < 0.6, "{worst}");
}

#[test]
fn circle_waypoints_give_a_closed_path_of_curvature_near_one_over_r() {
    let mut csv = String::from("x,y\n");
    let n = 40;
    for i in 0..=n {
        let a = 2.0 * PI * (i % n) as f64 / n as f64;
        csv += &format!("{},{}\n", 5.0 * a.cos(), 5.0 * a.sin());
    }
    let p = parse_csv(FsPath::new("c.csv"), &csv).unwrap().path;
    assert!(p.closed);
    assert!((p.length() - 2.0 * PI * 5.0).abs() < 1e-2, "{}", p.length());
    for q in clfcert_core::path::pieces(&p) {
        assert!(q.kappa.lo > 0.19 && q.kappa.hi < 0.21, "{:?}", q.kappa);
    }
}

#[test]
fn f1tenth_track_reads_as_a_closed_corridor() {
    let text = std::fs::read_to_string(common::path("paths/track_oval.csv")).unwrap();
    let p = parse_csv(FsPath::new("t.csv"), &text).unwrap().path;
    assert!(p.closed && p.corridor.is_some());
    for q in clfcert_core::path::pieces(&p) {
        assert_eq!(q.corridor, Some((1.0, 1.0)));
    }
}

/// Regression (issue 15): a track whose header names the columns in another order was read
/// in file order silently. Columns are read by name, in any order; a header naming an unknown
/// column is refused at its line.
#[test]
fn regression_a_track_header_in_another_order_is_read_by_name() {
    let text = std::fs::read_to_string(common::path("paths/track_oval.csv")).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let reordered: String = std::iter::once("# w_tr_left_m, y_m, x_m, w_tr_right_m".to_string())
        .chain(
            rows.iter()
                .map(|r| format!("{},{},{},{}", "0.5", r[1], r[0], r[2])),
        )
        .collect::<Vec<_>>()
        .join("\n");
    let p = parse_csv(FsPath::new("t.csv"), &reordered).unwrap().path;
    let q = parse_csv(FsPath::new("t.csv"), &text).unwrap().path;
    assert_eq!(p.start.pos(), q.start.pos());
    for piece in clfcert_core::path::pieces(&p) {
        // right = the file's w_tr_right_m column, left = the 0.5 written first.
        assert_eq!(piece.corridor, Some((1.0, 0.5)));
    }
    let named = "x,y\n0,0\n1,0.5\n2,0\n3,0.5\n";
    let swapped = "y,x\n0,0\n0.5,1\n0,2\n0.5,3\n";
    let a = parse_csv(FsPath::new("w.csv"), named).unwrap().path;
    let b = parse_csv(FsPath::new("w.csv"), swapped).unwrap().path;
    assert_eq!(a.length(), b.length());
    let err = |t: &str| {
        parse_csv(FsPath::new("w.csv"), t)
            .err()
            .unwrap()
            .to_string()
    };
    let e = err("x,z\n0,0\n1,1\n2,0\n");
    assert!(e.contains("w.csv: line 1") && e.contains("\"z\""), "{e}");
    let e = err("x,x\n0,0\n1,1\n2,0\n");
    assert!(e.contains("named twice"), "{e}");
}

/// A funnel of half-width 0.3 m to the left of a straight path: a square whose corner is
/// 1 mm outside is proved clear, 1 mm inside is not; likewise for a circle.
#[test]
fn polygon_corner_just_inside_or_just_outside_the_funnel() {
    let p = line(10.0);
    let piece = clfcert_core::path::pieces(&p)[0];
    let r = Cell::of(&piece, 0.3, 0.2).unwrap();
    let diamond = |tip_y: f64| {
        vec![
            [5.0, tip_y],
            [5.5, tip_y + 0.5],
            [5.0, tip_y + 1.0],
            [4.5, tip_y + 0.5],
        ]
    };
    assert!(r.misses_polygon(&diamond(0.301)));
    assert!(!r.misses_polygon(&diamond(0.299)));
    // To the right: the funnel's right half-width is 0.2.
    let below = |tip_y: f64| {
        vec![
            [5.0, tip_y],
            [4.5, tip_y - 0.5],
            [5.0, tip_y - 1.0],
            [5.5, tip_y - 0.5],
        ]
    };
    assert!(r.misses_polygon(&below(-0.201)));
    assert!(!r.misses_polygon(&below(-0.199)));
    // Past the ends (the rectangle ends at the chord's ends, up to rounding).
    assert!(r.misses_polygon(&[[10.001, 0.0], [11.0, -0.1], [11.0, 0.1]]));
    // Circles: the distance is exact up to rounding.
    assert!((r.distance_lb([5.0, 1.0]) - 0.7).abs() < 1e-9);
    assert!(r.misses_circle([5.0, 0.501], 0.2) && !r.misses_circle([5.0, 0.499], 0.2));
    assert!((r.distance_lb([13.0, 4.3]) - 5.0).abs() < 1e-9);
}

/// On an arc the funnel cells grow by the offset curves' sagitta (< 1e-4 m here): a corner
/// 0.2 mm outside the funnel around a 4 m circle is proved clear, 0.1 mm inside is not.
#[test]
fn obstacle_near_a_curved_funnel_edge() {
    let p = arc(4.0, PI);
    let pieces = clfcert_core::path::pieces(&p);
    // Outer edge of the right side (the right of a left turn is outside): radius 4.2.
    let a: f64 = 1.0;
    let clear = |gap: f64| {
        let rr = 4.2 + gap;
        let tip = [rr * a.cos(), rr * a.sin()];
        let out = [(rr + 0.5) * a.cos(), (rr + 0.5) * a.sin()];
        let side = [-(a.sin()) * 0.3, a.cos() * 0.3];
        let poly = vec![
            tip,
            [out[0] + side[0], out[1] + side[1]],
            out,
            [out[0] - side[0], out[1] - side[1]],
        ];
        let poly = if clockwise(&poly) {
            poly.into_iter().rev().collect()
        } else {
            poly
        };
        pieces
            .iter()
            .all(|q| Cell::of(q, 0.3, 0.2).unwrap().misses_polygon(&poly))
    };
    assert!(clear(2e-4), "0.2 mm outside is proved clear");
    assert!(!clear(-1e-4), "0.1 mm inside is never proved clear");
}

fn clockwise(v: &[[f64; 2]]) -> bool {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum::<f64>()
        < 0.0
}

#[test]
fn segment_distance_is_a_lower_bound_and_exact_for_simple_cases() {
    assert!((segment_distance_lb([0., 0.], [1., 0.], [2., 0.], [3., 0.]) - 1.0).abs() < 1e-12);
    assert!((segment_distance_lb([0., 0.], [1., 0.], [0.5, 0.3], [0.5, 2.]) - 0.3).abs() < 1e-12);
    assert_eq!(
        segment_distance_lb([0., 0.], [1., 1.], [0., 1.], [1., 0.]),
        0.0
    );
    assert!(
        (segment_distance_lb([0., 0.], [3., 0.], [3.6, 0.6], [3.6, 3.6]) - 0.6f64.hypot(0.6)).abs()
            < 1e-12
    );
}

#[test]
fn the_bottleneck_sees_a_hairpin() {
    // Out 5 m, a U-turn of radius 1, back 5 m: the two straights are 2 m apart.
    let p = toml(
        "[start]\nx = 0.0\ny = 0.0\nheading = 0.0\n[[segment]]\ntype = \"line\"\nlength = 5.0\n[[segment]]\ntype = \"arc\"\nradius = 1.0\nangle = 3.141592653589793\n[[segment]]\ntype = \"line\"\nlength = 5.0\n",
    );
    let pieces = clfcert_core::path::pieces(&p);
    let b = clfcert_core::path::geometry::bottleneck(&pieces, PI, false);
    assert!(b <= 2.0 + 1e-9 && b > 1.9, "{b}");
}

/// The closest approach of points at least `sep` apart along the path, from dense samples,
/// with the separation measured in true arc length (the sum of the chords between the
/// samples: a spline's parameter is not its arc length).
fn sampled_bottleneck(p: &Path, sep: f64) -> f64 {
    let track = clfcert_input::path::track::Track::new(p);
    let len = track.length();
    let n = 1500;
    let pts: Vec<[f64; 2]> = (0..=n)
        .map(|i| track.at(len * i as f64 / n as f64).0.pos())
        .collect();
    let mut arc = vec![0.0];
    for w in pts.windows(2) {
        arc.push(arc[arc.len() - 1] + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
    }
    let total = arc[n];
    let mut best = f64::INFINITY;
    for i in 0..=n {
        for j in i + 1..=n {
            let d = arc[j] - arc[i];
            let d = if p.closed { d.min(total - d) } else { d };
            if d >= sep {
                best = best.min((pts[i][0] - pts[j][0]).hypot(pts[i][1] - pts[j][1]));
            }
        }
    }
    best
}

#[test]
fn the_tree_bottleneck_is_sound_and_no_looser_than_all_pairs() {
    // Regression: the all-pairs search took 15 s on an 800-point 400 m track.
    use clfcert_core::path::geometry::{bottleneck, bottleneck_all_pairs};
    let root = FsPath::new(env!("CARGO_MANIFEST_DIR"));
    let mut checked = 0;
    for name in [
        "paths/circle.toml",
        "paths/avoidance.toml",
        "paths/reject_tight_curve.toml",
        "paths/track_oval.csv",
        "paths/waypoints_s_curve.csv",
        "paths/reject_track_narrow.csv",
        "tests/data/spline_arc_length.csv",
    ] {
        let p = clfcert_input::path::files::load(&root.join(name))
            .unwrap()
            .path;
        let pieces = clfcert_core::path::pieces(&p);
        for sep in [0.5, 2.0, 0.3 * p.length(), 9.9738] {
            let tree = bottleneck(&pieces, sep, p.closed);
            let all = bottleneck_all_pairs(&pieces, sep, p.closed);
            let sampled = sampled_bottleneck(&p, sep);
            assert!(
                all <= tree,
                "{name} sep {sep}: tree {tree} below all pairs {all}"
            );
            assert!(
                tree <= sampled + 1e-9,
                "{name} sep {sep}: tree {tree} above the sampled {sampled}"
            );
            // As tight as all pairs, up to the sagitta slack of pruned pairs.
            assert!(
                tree - all <= 1e-3 * (1.0 + all.abs()) || all == tree,
                "{name}: {tree} vs {all}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 28);
    // A single piece that turns back on itself gets no bound (it was +inf).
    let p = toml(
        "[start]\nx = 0.0\ny = 0.0\nheading = 0.0\n[[segment]]\ntype = \"clothoid\"\nk0 = 100.0\nk1 = 100.0\nlength = 0.05\n",
    );
    let pieces = clfcert_core::path::pieces(&p);
    assert_eq!(pieces.len(), 1);
    assert_eq!(bottleneck(&pieces, PI / 100.0, false), 0.0);
}

/// The extremes of the path's own curvature over 10⁵ samples by arc length.
fn sampled_curvature(p: &Path) -> (f64, f64) {
    let len = p.length();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..=100_000 {
        let s = len * i as f64 / 100_000.0;
        let k = p.segments.partition_point(|g| g.s0 <= s).saturating_sub(1);
        let g = &p.segments[k];
        let c = g.curvature((s - g.s0).clamp(0.0, g.length));
        lo = lo.min(c);
        hi = hi.max(c);
    }
    (lo, hi)
}

#[test]
fn the_recorded_curvature_is_within_one_percent_of_the_paths_own() {
    // Regression: the natural interval extension over a 5 cm spline piece overestimated the
    // curvature by 15-25 % (a track was rejected for that slack alone).
    let root = FsPath::new(env!("CARGO_MANIFEST_DIR"));
    let clothoids = toml(
        "[start]\nx = 0.0\ny = 0.0\nheading = 0.0\n\
         [[segment]]\ntype = \"line\"\nlength = 2.0\n\
         [[segment]]\ntype = \"clothoid\"\nk0 = 0.0\nk1 = 1.2\nlength = 2.0\n\
         [[segment]]\ntype = \"arc\"\nradius = 0.8333333333333334\nangle = 1.0\n\
         [[segment]]\ntype = \"clothoid\"\nk0 = 1.2\nk1 = -0.5\nlength = 3.0\n\
         [[segment]]\ntype = \"line\"\nlength = 2.0\n",
    );
    let mut paths = vec![("clothoids".to_string(), clothoids)];
    for name in [
        "paths/track_oval.csv",
        "paths/waypoints_s_curve.csv",
        "paths/reject_track_narrow.csv",
        "tests/data/track_400m.csv",
    ] {
        paths.push((
            name.into(),
            clfcert_input::path::files::load(&root.join(name))
                .unwrap()
                .path,
        ));
    }
    for (name, p) in paths {
        let pieces = clfcert_core::path::pieces(&p);
        let k = clfcert::mission::recorded_curvature(&p, &pieces);
        let (lo, hi) = sampled_curvature(&p);
        let top = lo.abs().max(hi.abs());
        assert!(
            k.lo <= lo && hi <= k.hi,
            "{name}: [{}, {}] misses the samples [{lo}, {hi}]",
            k.lo,
            k.hi
        );
        assert!(
            k.mag() <= 1.01 * top,
            "{name}: {} is more than 1 % above the samples' {top}",
            k.mag()
        );
        eprintln!(
            "{name}: recorded |kappa| <= {} vs sampled {top} (+{:.3} %)",
            k.mag(),
            100.0 * (k.mag() / top - 1.0)
        );
    }
}

// ---- Path files: bad input names the file and the line.

fn err_toml(text: &str) -> String {
    match parse_toml(FsPath::new("bad.toml"), text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

const HEAD: &str = "[start]\nx = 0.0\ny = 0.0\nheading = 0.0\n";

#[test]
fn bad_path_files_are_clear_errors_with_a_line() {
    let cases = [
        (
            "[[segment]]\ntype = \"line\"\nlength = 0.0\n",
            "line 5",
            "length",
        ),
        (
            "[[segment]]\ntype = \"arc\"\nradius = 0.0\nangle = 1.0\n",
            "line 5",
            "radius",
        ),
        (
            "[[segment]]\ntype = \"line\"\nlength = nan\n",
            "line 5",
            "length",
        ),
        (
            "[[segment]]\ntype = \"line\"\nlength = 1.0\nwidth = 2.0\n",
            "line 5",
            "unknown field",
        ),
        (
            "[[segment]]\ntype = \"spiral\"\nlength = 1.0\n",
            "line",
            "spiral",
        ),
        (
            "[[segment]]\ntype = \"arc\"\nradius = 1.0\nangle = 180.0\n",
            "line 5",
            "angle",
        ),
        (
            "[[segment]]\ntype = \"line\"\nlength = 1e9\n",
            "line 5",
            "length",
        ),
        (
            "[[segment]]\ntype = \"clothoid\"\nk0 = 0.0\nk1 = 1e4\nlength = 1.0\n",
            "line 5",
            "curvature",
        ),
        (
            "[[segment]]\ntype = \"line\"\nlength = 1.0\n[[obstacle]]\ntype = \"polygon\"\nvertices = [[0.0, 0.0], [1.0, 0.0], [0.2, 0.2], [0.0, 1.0]]\n",
            "line 8",
            "convex",
        ),
        (
            "[[segment]]\ntype = \"line\"\nlength = 1.0\n[[obstacle]]\ntype = \"circle\"\ncenter = [1.0, 1.0]\nradius = -1.0\n",
            "line 8",
            "radius",
        ),
    ];
    for (body, at, what) in cases {
        let e = err_toml(&format!("{HEAD}{body}"));
        assert!(e.starts_with("bad.toml: "), "{e}");
        assert!(e.contains(at) && e.to_lowercase().contains(what), "{e}");
    }
    // No segments; a start in degrees; a lap that does not close.
    assert!(err_toml(HEAD).contains("segment"));
    assert!(err_toml("[start]\nx = 0.0\ny = 0.0\nheading = 270.0\n[[segment]]\ntype = \"line\"\nlength = 1.0\n").contains("radians"));
    let e = err_toml(&format!(
        "closed = true\n{HEAD}[[segment]]\ntype = \"arc\"\nradius = 2.0\nangle = 6.0\n"
    ));
    assert!(e.contains("closed"), "{e}");
}

#[test]
fn a_path_that_crosses_itself_is_refused() {
    // One and a half laps of a circle.
    let e = err_toml(&format!(
        "{HEAD}[[segment]]\ntype = \"arc\"\nradius = 2.0\nangle = 9.42\n"
    ));
    assert!(e.contains("crosses itself"), "{e}");
    // A figure of eight made of two touching laps is refused too.
    let e = err_toml(&format!(
        "{HEAD}[[segment]]\ntype = \"line\"\nlength = 3.0\n[[segment]]\ntype = \"arc\"\nradius = 1.0\nangle = 4.0\n[[segment]]\ntype = \"line\"\nlength = 4.0\n"
    ));
    assert!(e.contains("crosses itself"), "{e}");
}

#[test]
fn bad_csv_files_are_clear_errors_with_a_line() {
    let cases = [
        ("x,y\n0,0\n1,0\n1,0\n2,1\n", "line 4", "repeats"),
        ("x,y\n0,0\n1,zero\n2,1\n", "line 3", "numbers"),
        ("x,y\n0,0\n1,0,3\n2,1\n", "line 3", "columns"),
        ("x,y\n0,0\n1,inf\n2,1\n", "line 3", "non-finite"),
        ("x,y\n0,0\n1,1\n", "", "at least 3"),
        (
            "# x_m, y_m, w_tr_right_m, w_tr_left_m\n0,0,1,1\n5,0,1,-1\n5,5,1,1\n",
            "line 3",
            "half-widths",
        ),
        (
            "# x_m, y_m, w_tr_right_m, w_tr_left_m\n0,0,1,1\n5,0\n5,5,1,1\n",
            "line 3",
            "columns",
        ),
    ];
    for (text, at, what) in cases {
        let e = match parse_csv(FsPath::new("bad.csv"), text) {
            Ok(_) => panic!("accepted:\n{text}"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.starts_with("bad.csv: ") && e.contains(at) && e.contains(what),
            "{e}"
        );
    }
}

#[test]
fn obstacles_are_read_counter_clockwise() {
    let p = toml(&format!(
        "{HEAD}[[segment]]\ntype = \"line\"\nlength = 1.0\n[[obstacle]]\ntype = \"polygon\"\nvertices = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.5]]\n"
    ));
    let Obstacle::Polygon { vertices } = &p.obstacles[0] else {
        panic!()
    };
    assert!(!clockwise(vertices));
}

fn seg_strategy() -> impl Strategy<Value = String> {
    prop_oneof![
        (0.05f64..20.0).prop_map(|l| format!("[[segment]]\ntype = \"line\"\nlength = {l}\n")),
        (0.3f64..20.0, any::<bool>(), 0.01f64..3.0).prop_map(|(r, left, a)| format!(
            "[[segment]]\ntype = \"arc\"\nradius = {}\nangle = {a}\n",
            if left { r } else { -r }
        )),
        (-2.0f64..2.0, -2.0f64..2.0, 0.05f64..10.0).prop_map(|(k0, k1, l)| format!(
            "[[segment]]\ntype = \"clothoid\"\nk0 = {k0}\nk1 = {k1}\nlength = {l}\n"
        )),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Random valid path files parse or are refused with an error (never a panic); the
    /// pieces of a parsed path enclose its curvature and chain continuously; projecting
    /// any pose gives finite numbers.
    #[test]
    fn random_paths_never_panic(
        segs in proptest::collection::vec(seg_strategy(), 1..6),
        x in -5.0f64..5.0, y in -5.0f64..5.0, h in -3.0f64..3.0,
        qx in -30.0f64..30.0, qy in -30.0f64..30.0, qh in -10.0f64..10.0,
    ) {
        let text = format!("[start]\nx = {x}\ny = {y}\nheading = {h}\n{}", segs.concat());
        if let Ok(l) = parse_toml(FsPath::new("random.toml"), &text) {
            let p = l.path;
            let pieces = clfcert_core::path::pieces(&p);
            for w in pieces.windows(2) {
                let gap = (w[0].b[0] - w[1].a[0]).hypot(w[0].b[1] - w[1].a[1]);
                prop_assert!(gap <= 1e-6, "pieces do not chain: gap {}", gap);
            }
            let starts = clfcert_core::path::truth::starts(&p);
            for (i, seg) in p.segments.iter().enumerate() {
                for q in clfcert_core::path::pieces::segment_pieces(seg, &starts[i], i) {
                    let u = 0.5 * (q.s[0] + q.s[1]) - seg.s0;
                    let k = seg.curvature(u);
                    prop_assert!(q.kappa.lo <= k && k <= q.kappa.hi);
                }
            }
            let pr = p.project([qx, qy], qh);
            prop_assert!(pr.state[0].is_finite() && pr.state[1].is_finite() && pr.s.is_finite());
            prop_assert!(pr.state[1].abs() <= PI + 1e-12);
        }
    }
}

/// Regression (found by the monitor's campaign as measurement jumps): a foot point just past
/// a segment's end was clamped to that end, so d and θ were measured against the end point
/// (θ off by up to κ·0.1 rad). The foot must continue into the next segment.
#[test]
fn follow_crosses_segment_joins() {
    use clfcert_input::path::track::Track;
    for file in ["paths/avoidance.toml", "paths/circle.toml"] {
        let loaded = clfcert_input::path::files::load(&common::path(file)).unwrap();
        let track = Track::new(&loaded.path);
        let len = track.length();
        let mut worst: f64 = 0.0;
        let mut s = 0.2;
        while s < len - 0.2 {
            let (p, _) = track.at(s);
            let (d, th) = (0.07, 0.1);
            let q = [p.x - d * p.heading.sin(), p.y + d * p.heading.cos()];
            for hint in [s - 0.04, s + 0.04] {
                let foot = track.follow(q, p.heading + th, Some(hint), 1.0);
                worst = worst.max((foot.d - d).abs()).max((foot.theta - th).abs());
                worst = worst.max((foot.s - s).abs() * 1e-3);
            }
            s += 0.013;
        }
        assert!(worst < 1e-6, "{file}: worst error {worst}");
    }
}
