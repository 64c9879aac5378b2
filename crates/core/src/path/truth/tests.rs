#![allow(clippy::disallowed_methods)] // libm builds the test paths

use super::*;
use clfcert_input::path::files::{load, parse_toml};
use rug::Float;
use std::path::Path;

const BITS: u32 = 256;

fn f(x: f64) -> Float {
    Float::with_val(BITS, x)
}

fn holds(i: Ivl, v: &Float) -> bool {
    *v >= i.lo && *v <= i.hi
}

/// The exact point of an arc (or a line for r = ∞) at u, in MPFR.
fn arc_point(p: Pose, r: f64, u: f64) -> (Float, Float) {
    if r.is_infinite() {
        let (s, c) = (f(p.heading).sin(), f(p.heading).cos());
        return (f(p.x) + f(u) * c, f(p.y) + f(u) * s);
    }
    let hp = f(p.heading) + f(u) / f(r);
    let x = f(p.x) + f(r) * (hp.clone().sin() - f(p.heading).sin());
    let y = f(p.y) - f(r) * (hp.cos() - f(p.heading).cos());
    (x, y)
}

fn segment(text: &str) -> Segment {
    let l = parse_toml(Path::new("t.toml"), text).unwrap();
    l.path.segments[0].clone()
}

fn start(x: f64, y: f64, h: f64) -> String {
    format!("[start]\nx = {x}\ny = {y}\nheading = {h}\n")
}

/// Lines and arcs, a clothoid of constant curvature (an arc: the stepping path with a
/// closed form) and one of zero curvature (a line): the exact points lie in the enclosures
/// at every cut, headings far past the trigonometric tables included.
#[test]
fn the_true_poses_hold_the_exact_points() {
    let cases: Vec<(String, f64)> = vec![
        (
            "[[segment]]\ntype = \"line\"\nlength = 80.0\n".into(),
            f64::INFINITY,
        ),
        (
            "[[segment]]\ntype = \"arc\"\nradius = 7.5\nangle = 6.0\n".into(),
            7.5,
        ),
        (
            "[[segment]]\ntype = \"arc\"\nradius = -900000.0\nangle = 0.0004\n".into(),
            -900000.0,
        ),
        (
            "[[segment]]\ntype = \"clothoid\"\nk0 = 0.4\nk1 = 0.4\nlength = 3.0\n".into(),
            2.5,
        ),
        (
            "[[segment]]\ntype = \"clothoid\"\nk0 = 0.0\nk1 = 0.0\nlength = 2.0\n".into(),
            f64::INFINITY,
        ),
    ];
    for h in [0.3, -2.0, 64.7, 99.0] {
        for (seg_text, r) in &cases {
            let seg = segment(&(start(120.5, -33.25, h) + seg_text));
            for (u, _) in seg.chain() {
                let t = at(&seg, &Start::exact(seg.start), u);
                let (x, y) = arc_point(seg.start, *r, u);
                assert!(
                    holds(t.p[0], &x) && holds(t.p[1], &y),
                    "{seg_text} h = {h}, u = {u}: {:?} misses ({x}, {y})",
                    t.p
                );
                let hu = f(h) + if r.is_finite() { f(u) / f(*r) } else { f(0.0) };
                assert!(
                    holds(t.t[0], &hu.clone().cos()) && holds(t.t[1], &hu.sin()),
                    "{seg_text} h = {h}, u = {u}: tangent {:?}",
                    t.t
                );
            }
        }
    }
}

/// A clothoid that really turns: the enclosures hold a reference from the same rule on
/// steps 64 times finer, in MPFR (its own truncation is far below `CLOTHOID_ERR`).
#[test]
fn a_clothoid_is_enclosed_against_a_finer_reference() {
    let seg = segment(
        &(start(10.0, 5.0, 70.0)
            + "[[segment]]\ntype = \"clothoid\"\nk0 = -3.0\nk1 = 5.0\nlength = 0.9\n"),
    );
    let (k0, k1, l) = (f(-3.0), f(5.0), f(0.9));
    let phi = |s: &Float| f(70.0) + k0.clone() * s + (k1.clone() - &k0) / &l * s * s / 2u32;
    let (mut x, mut y, mut s0) = (f(10.0), f(5.0), f(0.0));
    let chain = seg.chain();
    for (u, _) in chain.iter().skip(1) {
        let n = 64u32;
        let h = Float::with_val(BITS, f(*u) - &s0) / n;
        for i in 0..n {
            let m = s0.clone() + h.clone() * (f(i as f64) + f(0.5));
            let r = h.clone() / 2u32;
            for (xk, wk) in GL_X.iter().zip(GL_W) {
                for sgn in [-1.0, 1.0] {
                    let p = phi(&(m.clone() + r.clone() * f(sgn * xk)));
                    x += r.clone() * f(wk) * p.clone().cos();
                    y += r.clone() * f(wk) * p.sin();
                }
            }
        }
        s0 = f(*u);
        let t = at(&seg, &Start::exact(seg.start), *u);
        assert!(holds(t.p[0], &x) && holds(t.p[1], &y), "u = {u}: {:?}", t.p);
        assert!(t.p[0].width() < 3e-9, "{:?}", t.p);
    }
}

/// A cubic's enclosure holds its exact point and tangent.
#[test]
fn a_cubic_is_enclosed() {
    let seg = Segment {
        kind: Kind::Cubic {
            x: [1.0, 2.0, -0.5, 0.25],
            y: [-3.0, 0.5, 1.5, -0.75],
        },
        start: Pose {
            x: 1.0,
            y: -3.0,
            heading: 0.5f64.atan2(2.0),
        },
        s0: 0.0,
        length: 2.2,
        origin: "point 1".into(),
    };
    for (u, p) in seg.chain() {
        let t = f(u / seg.length);
        let ev = |c: [f64; 4]| {
            f(c[0]) + t.clone() * (f(c[1]) + t.clone() * (f(c[2]) + t.clone() * f(c[3])))
        };
        let d1 = |c: [f64; 4]| f(c[1]) + t.clone() * (f(2.0 * c[2]) + t.clone() * f(3.0 * c[3]));
        let (x, y) = (ev([1.0, 2.0, -0.5, 0.25]), ev([-3.0, 0.5, 1.5, -0.75]));
        let (dx, dy) = (d1([1.0, 2.0, -0.5, 0.25]), d1([-3.0, 0.5, 1.5, -0.75]));
        let sp = (dx.clone() * &dx + dy.clone() * &dy).sqrt();
        let e = at(&seg, &Start::exact(seg.start), u);
        assert!(holds(e.p[0], &x) && holds(e.p[1], &y), "u = {u}");
        assert!(
            holds(e.t[0], &(dx / &sp)) && holds(e.t[1], &(dy / &sp)),
            "u = {u}"
        );
        assert!(
            e.offset(&p).pos < 1e-12 && e.offset(&p).dir < 1e-11,
            "u = {u}"
        );
    }
}

/// The error bounds measure the binary64 evaluation, they do not assume it: a chain off by
/// 1e-7 m and 1e-6 rad (as a libm far worse than glibc's would make it) is reported so.
#[test]
fn offsets_measure_a_wrong_evaluation() {
    let seg = segment(
        &(start(3.0, 4.0, 80.0) + "[[segment]]\ntype = \"arc\"\nradius = 12.0\nangle = 2.0\n"),
    );
    let good = offsets(&seg, &Start::exact(seg.start), &seg.chain());
    assert!(
        good.iter().all(|o| o.pos < 1e-10 && o.dir < 1e-11),
        "{good:?}"
    );
    let bad: Vec<(f64, Pose)> = seg
        .chain()
        .into_iter()
        .map(|(u, p)| {
            let q = Pose {
                x: p.x + 1e-7,
                heading: p.heading + 1e-6,
                ..p
            };
            (u, q)
        })
        .collect();
    for o in offsets(&seg, &Start::exact(seg.start), &bad) {
        assert!(
            o.pos >= 0.99e-7 && o.dir >= 0.99e-6 && o.heading() >= 1e-6,
            "{o:?}"
        );
    }
}

/// Tight on the shipped paths: the pieces' error bounds stay far below the funnel's growth
/// (κℓ²/8 ≈ 1e-4 m); they grow along the chain of segments (each clothoid adds its
/// quadrature bound, 1e-9 m).
#[test]
fn the_offsets_are_small_on_the_shipped_paths() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../paths");
    for entry in std::fs::read_dir(dir).unwrap() {
        let file = entry.unwrap().path();
        let Ok(l) = load(&file) else { continue };
        for (seg, start) in l.path.segments.iter().zip(starts(&l.path)) {
            for o in offsets(seg, &start, &seg.chain()) {
                assert!(o.pos < 1e-8 && o.dir < 1e-11, "{}: {o:?}", file.display());
            }
        }
    }
}

#[test]
fn sinc_is_enclosed() {
    for y in [0.0, 1e-300, 1e-9, 0.01, 0.125, -0.1, 0.13, 1.5, -3.9] {
        let e = sinc(Ivl::point(y));
        let exact = if y == 0.0 { f(1.0) } else { f(y).sin() / f(y) };
        assert!(holds(e, &exact), "{y}: {e:?}");
        // The series below 1/8 is tight to ulps; past it the table's absolute error over |y|.
        assert!(e.width() * y.abs().max(0.125) < 1e-12, "{y}: {e:?}");
    }
}

/// The file's exact pose after a line or an arc of length `len` from `p` (MPFR).
fn exact_after(p: (Float, Float, Float), kind: &Kind, len: f64) -> (Float, Float, Float) {
    let (x, y, h) = p;
    match kind {
        Kind::Line => (
            x + f(len) * h.clone().cos(),
            y + f(len) * h.clone().sin(),
            h,
        ),
        Kind::Arc { radius } => {
            let r = f(*radius);
            let h1 = h.clone() + Float::with_val(BITS, f(len) / &r);
            let x1 = x + r.clone() * (h1.clone().sin() - h.clone().sin());
            let y1 = y - r * (h1.clone().cos() - h.cos());
            (x1, y1, h1)
        }
        _ => unreachable!("lines and arcs"),
    }
}

/// Regression (review of the enclosed poses): each segment was enclosed from its binary64
/// start, the previous segment's libm end, so the enclosures followed the binary64 chain and
/// not the file's exact one; after 400 segments at heading 99 the exact path lay 1.2e-9 m
/// outside them. The starts are now the previous segments' enclosed true ends.
#[test]
fn regression_the_joins_follow_the_exact_chain() {
    let mut text = start(123456.7, -98765.4, 99.0);
    for i in 0..400 {
        text += match i % 4 {
            0 => "[[segment]]\ntype = \"arc\"\nradius = 0.37\nangle = 1.1\n",
            2 => "[[segment]]\ntype = \"arc\"\nradius = -0.37\nangle = 1.1\n",
            _ => "[[segment]]\ntype = \"line\"\nlength = 40.0\n",
        };
    }
    let path = parse_toml(Path::new("t.toml"), &text).unwrap().path;
    let mut exact = (f(123456.7), f(-98765.4), f(99.0));
    for (seg, start) in path.segments.iter().zip(starts(&path)) {
        assert!(
            holds(start.p[0], &exact.0) && holds(start.p[1], &exact.1) && holds(start.h, &exact.2)
        );
        exact = exact_after(exact, &seg.kind, seg.length);
        let end = at(seg, &start, seg.length);
        assert!(
            holds(end.p[0], &exact.0) && holds(end.p[1], &exact.1),
            "{}",
            seg.origin
        );
        // Widths grow along the chain (2e-11 m a segment here, at 1e5 m from the origin).
        assert!(end.p[0].width() < 1e-7, "{:?}", end.p);
    }
}

/// Regression (review): far from the origin each of a clothoid step's sixteen terms was
/// added to the absolute position and rounded outward there: a 1 km clothoid at y ≈ −1e6 m
/// had pos ≈ 5e-5 m, as large as the funnel's growth. Steps now sum their displacement.
#[test]
fn regression_a_far_clothoid_stays_tight() {
    let seg = segment(
        &(start(0.0, -999_999.0, 0.3)
            + "[[segment]]\ntype = \"clothoid\"\nk0 = 0.001\nk1 = 0.2\nlength = 1000.0\n"),
    );
    let worst = offsets(&seg, &Start::exact(seg.start), &seg.chain())
        .into_iter()
        .fold(0.0f64, |m, o| m.max(o.pos));
    assert!(worst < 1e-7, "{worst}");
}

/// The jumps the mission argument does not model (docs/soundness.md, "What is not
/// covered"): between a spline's consecutive cubics (each is its own coefficients) and at a
/// closed path's seam. Measured on the shipped paths: below 1e-9 m and 1e-9 rad.
#[test]
fn the_joins_and_seams_of_the_shipped_paths_are_below_a_nanometre() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../paths");
    for entry in std::fs::read_dir(dir).unwrap() {
        let file = entry.unwrap().path();
        let Ok(l) = load(&file) else { continue };
        let p = &l.path;
        let st = starts(p);
        let ends: Vec<TruePose> = (p.segments.iter().zip(&st))
            .map(|(s, start)| at(s, start, s.length))
            .collect();
        let mut jumps: Vec<(TruePose, TruePose)> = Vec::new();
        for (i, seg) in p.segments.iter().enumerate().skip(1) {
            if matches!(seg.kind, Kind::Cubic { .. }) {
                jumps.push((ends[i - 1], at(seg, &st[i], 0.0)));
            }
        }
        if p.closed {
            jumps.push((ends[ends.len() - 1], at(&p.segments[0], &st[0], 0.0)));
        }
        for (a, b) in jumps {
            let (gap, turn) = (apart(a.p, b.p), apart(a.t, b.t));
            assert!(
                gap < 1e-9 && turn < 1e-9,
                "{}: {gap:e} m, {turn:e}",
                file.display()
            );
        }
    }
}
