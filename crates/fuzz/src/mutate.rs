//! Seeded byte mutations of a seed corpus (no coverage feedback: the stable toolchain has
//! none). Each input is a seed with 1 to 8 mutations: bit flips, interesting bytes, deleted,
//! duplicated or spliced ranges, and tokens that parsers of these formats get wrong (special
//! numbers, brackets, quotes, a BOM, NUL, very long digits).

pub use clfcert_core::rng::Rng;

const TOKENS: &[&str] = &[
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e309",
    "-1e309",
    "1e-320",
    "0",
    "-0",
    "-0.0",
    "1e300",
    "1e-300",
    "-1",
    "2",
    "99999999999999999999999999",
    "0.1",
    "[",
    "]",
    "{",
    "}",
    "[[",
    "]]",
    "\"",
    "'",
    ",",
    ":",
    "=",
    "\n",
    "\r\n",
    " ",
    "\t",
    "#",
    "\u{feff}",
    "\0",
    "\\",
    "\\u0000",
    "true",
    "false",
    "null",
    "[]",
    "{}",
    "[1, 2]",
    "\"x\"",
    "1.7976931348623157e308",
    "4.9e-324",
    "[[segment]]",
    "type = \"arc\"",
    "radius = 0",
    "angle = 1e9",
    "length = -1",
    "\"layers\"",
    "\"weight\"",
    "\"bias\"",
    "\"activation\"",
    "\"relu\"",
    "\"u\": 1",
    "\"u\": 1, \"u\": 2",
    "x_m, y_m, w_tr_right_m, w_tr_left_m",
    "y,x",
    "\u{00e9}",
    "\u{ff}",
];

/// One mutation of `data` in place; `other` is another seed for splicing.
fn once(rng: &mut Rng, data: &mut Vec<u8>, other: &[u8]) {
    let n = data.len();
    match rng.below(9) {
        0 if n > 0 => {
            let i = rng.below(n);
            data[i] ^= 1 << rng.below(8);
        }
        1 if n > 0 => {
            let i = rng.below(n);
            data[i] = [0, 0xff, 0x7f, 0x80, b'9', b'-', b'.', b'e'][rng.below(8)];
        }
        2 if n > 0 => {
            let a = rng.below(n);
            let len = 1 + rng.below((n - a).min(64));
            data.drain(a..a + len);
        }
        3 if n > 0 => {
            let a = rng.below(n);
            let len = 1 + rng.below((n - a).min(256));
            let chunk = data[a..a + len].to_vec();
            let at = rng.below(n + 1);
            data.splice(at..at, chunk);
        }
        4 if !other.is_empty() => {
            // Splice: a prefix of this input and a suffix of the other seed.
            let cut = rng.below(n + 1);
            let from = rng.below(other.len());
            data.truncate(cut);
            data.extend_from_slice(&other[from..]);
        }
        5 if n > 0 => {
            // Replace a run of number characters with a token.
            let i = rng.below(n);
            let num = |b: u8| b.is_ascii_digit() || b"+-.eE".contains(&b);
            let (mut a, mut b) = (i, i);
            while a > 0 && num(data[a - 1]) {
                a -= 1;
            }
            while b < n && num(data[b]) {
                b += 1;
            }
            let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
            data.splice(a..b, t.iter().copied());
        }
        6 => {
            let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
            let at = rng.below(n + 1);
            data.splice(at..at, t.iter().copied());
        }
        7 if n > 0 => {
            // Truncate.
            data.truncate(rng.below(n));
        }
        _ => {
            // Repeat a line (many segments, layers, rows).
            let lines: Vec<usize> = data
                .iter()
                .enumerate()
                .filter(|(_, b)| **b == b'\n')
                .map(|(i, _)| i)
                .collect();
            if lines.len() >= 2 {
                let k = rng.below(lines.len() - 1);
                let line = data[lines[k]..lines[k + 1]].to_vec();
                let times = 1 + rng.below(64);
                for _ in 0..times {
                    data.splice(lines[k]..lines[k], line.iter().copied());
                }
            }
        }
    }
}

/// A mutated copy of one of `seeds`.
pub fn input(rng: &mut Rng, seeds: &[Vec<u8>]) -> Vec<u8> {
    let mut d = seeds[rng.below(seeds.len())].clone();
    let other = &seeds[rng.below(seeds.len())];
    for _ in 0..1 + rng.below(8) {
        once(rng, &mut d, other);
    }
    d
}
