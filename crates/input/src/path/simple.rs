//! The input check that a path does not cross itself (a float test of the chords between
//! the segments' cuts: it rejects a malformed file, it proves nothing).

use super::Path;

/// A chord between two consecutive cuts: its ends and its arc-length range.
struct Chord {
    a: [f64; 2],
    b: [f64; 2],
    s: [f64; 2],
}

fn chords(path: &Path) -> Vec<Chord> {
    let mut out = Vec::new();
    for seg in &path.segments {
        let chain = seg.chain();
        for w in chain.windows(2) {
            out.push(Chord {
                a: w[0].1.pos(),
                b: w[1].1.pos(),
                s: [seg.s0 + w[0].0, seg.s0 + w[1].0],
            });
        }
    }
    out
}

/// Input check: a path must not cross itself (chords of pieces that are not neighbours
/// along the path must not meet). Float test: an input error, not a proof. A sweep over the
/// chords sorted by their least x: only chords whose x-ranges overlap are compared
/// (O(n log n) on tracks; it was all pairs, 2·10⁸ tests at 20,000 chords).
pub(crate) fn check_simple(path: &Path) -> Result<(), String> {
    let pieces = chords(path);
    let n = pieces.len();
    let total = path.length();
    let xr = |c: &Chord| (c.a[0].min(c.b[0]), c.a[0].max(c.b[0]));
    let yr = |c: &Chord| (c.a[1].min(c.b[1]), c.a[1].max(c.b[1]));
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| xr(&pieces[i]).0.total_cmp(&xr(&pieces[j]).0));
    for (k, &i) in order.iter().enumerate() {
        let (x1, y1) = (xr(&pieces[i]), yr(&pieces[i]));
        for &j in &order[k + 1..] {
            let x2 = xr(&pieces[j]);
            if x2.0 > x1.1 {
                break;
            }
            let y2 = yr(&pieces[j]);
            if y2.0 > y1.1 || y1.0 > y2.1 {
                continue;
            }
            let (i, j) = (i.min(j), i.max(j));
            if j < i + 2 || (path.closed && i == 0 && j == n - 1) {
                continue;
            }
            let (p, q) = (&pieces[i], &pieces[j]);
            // Pieces less than a car length apart along the path are neighbours.
            let gap = q.s[0] - p.s[1];
            let gap = if path.closed {
                gap.min(total - (q.s[1] - p.s[0]))
            } else {
                gap
            };
            if gap < 0.05 {
                continue;
            }
            if crosses(p.a, p.b, q.a, q.b) {
                return Err(format!(
                    "the path crosses itself near ({:.3}, {:.3}) (arc lengths {:.3} m and {:.3} m)",
                    p.a[0], p.a[1], p.s[0], q.s[0]
                ));
            }
        }
    }
    Ok(())
}

fn crosses(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let o = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    };
    let (o1, o2, o3, o4) = (o(a, b, c), o(a, b, d), o(c, d, a), o(c, d, b));
    o1 * o2 < 0.0 && o3 * o4 < 0.0
}
