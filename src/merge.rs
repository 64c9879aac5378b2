//! `clfcert merge PART…`: joins the partial certificates of a proof split across machines
//! (`certify --shard K/N`) into one whole certificate.
//!
//! Every part covers the same root with the same initial cover (the root split `depth`
//! times); initial box i is proved by part (i mod N) + 1 and left as a `shard` leaf in the
//! others. The merge checks that the parts are the N parts of one proof — same model file,
//! same parameters, same controller, same conditions, every index exactly once — and that
//! each initial box is proved by its owner and left by the others, then splices the owners'
//! subtrees under the common prefix. The result is an ordinary certificate: `clfcert audit`
//! re-checks it like any other (the merge itself proves nothing).

use clfcert_cert::verdict::Verdict;
use clfcert_cert::{
    Certificate, ConditionCert, ConditionKind, Counterexample, Cover, Leaf, Method, Proof,
};
use clfcert_input::error::InputError;
use inari::Interval;
use std::path::PathBuf;

/// The subtrees below the initial cover, in pre-order: (split string, leaves).
fn subtrees(cover: &Cover, depth: u32) -> Result<Vec<(String, Vec<Leaf>)>, String> {
    let chars: Vec<char> = cover.splits.chars().collect();
    let mut pos = 0usize;
    let mut leaf = 0usize;
    let mut out = Vec::new();
    // A whole subtree starting at `pos`: returns its end.
    fn skip(chars: &[char], mut pos: usize, leaves: &mut usize) -> Result<usize, String> {
        let mut need = 1usize;
        while need > 0 {
            match chars.get(pos) {
                Some('.') => {
                    need -= 1;
                    *leaves += 1;
                }
                Some('d') | Some('t') => need += 1,
                _ => return Err("malformed split string".into()),
            }
            pos += 1;
        }
        Ok(pos)
    }
    fn walk(
        k: u32,
        depth: u32,
        chars: &[char],
        pos: &mut usize,
        leaf: &mut usize,
        cover: &Cover,
        out: &mut Vec<(String, Vec<Leaf>)>,
    ) -> Result<(), String> {
        if k < depth {
            let want = if k % 2 == 0 { 'd' } else { 't' };
            if chars.get(*pos) != Some(&want) {
                return Err(format!(
                    "the initial cover is not {depth} alternating splits"
                ));
            }
            *pos += 1;
            walk(k + 1, depth, chars, pos, leaf, cover, out)?;
            return walk(k + 1, depth, chars, pos, leaf, cover, out);
        }
        let start = (*pos, *leaf);
        *pos = skip(chars, *pos, leaf)?;
        let leaves = cover
            .leaves
            .get(start.1..*leaf)
            .ok_or("fewer leaves than the split string")?
            .to_vec();
        out.push((chars[start.0..*pos].iter().collect(), leaves));
        Ok(())
    }
    walk(0, depth, &chars, &mut pos, &mut leaf, cover, &mut out)?;
    if pos != chars.len() || leaf != cover.leaves.len() {
        return Err("the split string and the leaves do not match".into());
    }
    Ok(out)
}

/// Joins the covers of the parts (`covers[k]` from part k + 1).
fn merge_covers(covers: &[&Cover], depth: u32, what: &str) -> Result<Cover, String> {
    let n = covers.len();
    let root = covers[0].root;
    let mut parts = Vec::new();
    for (k, c) in covers.iter().enumerate() {
        if c.root != root {
            return Err(format!("{what}: part {} covers another root", k + 1));
        }
        parts.push(subtrees(c, depth).map_err(|e| format!("{what}: part {}: {e}", k + 1))?);
    }
    let mut splits = String::new();
    let mut leaves = Vec::new();
    let mut i = 0usize;
    fn prefix(
        k: u32,
        depth: u32,
        splits: &mut String,
        i: &mut usize,
        f: &mut dyn FnMut(usize, &mut String),
    ) {
        if k < depth {
            splits.push(if k % 2 == 0 { 'd' } else { 't' });
            prefix(k + 1, depth, splits, i, f);
            prefix(k + 1, depth, splits, i, f);
        } else {
            f(*i, splits);
            *i += 1;
        }
    }
    let mut err = None;
    prefix(0, depth, &mut splits, &mut i, &mut |b, s| {
        let owner = b % n;
        for (k, p) in parts.iter().enumerate() {
            let is_shard = p[b].0 == "." && p[b].1[0].by == Method::Shard;
            if k == owner && is_shard {
                err.get_or_insert(format!(
                    "{what}: initial box {b} is not proved by its owner, part {}",
                    k + 1
                ));
            }
            if k != owner && !is_shard {
                err.get_or_insert(format!(
                    "{what}: part {} proves initial box {b}, which belongs to part {}",
                    k + 1,
                    owner + 1
                ));
            }
        }
        s.push_str(&parts[owner][b].0);
        leaves.extend(parts[owner][b].1.iter().cloned());
    });
    match err {
        Some(e) => Err(e),
        None => Ok(Cover {
            root,
            splits,
            leaves,
        }),
    }
}

fn hi_of(lo: f64, hi: f64) -> f64 {
    (Interval::try_from((hi, hi)).unwrap_or(Interval::ENTIRE)
        - Interval::try_from((lo, lo)).unwrap_or(Interval::ENTIRE))
    .inf()
}

fn closed_bounds(c: &Cover) -> impl Iterator<Item = f64> + '_ {
    c.leaves
        .iter()
        .filter(|l| l.by.closes())
        .filter_map(|l| l.bound)
}

/// Merges one condition over the parts.
fn merge_condition(ccs: &[&ConditionCert], depth: u32, v_lo: f64) -> Result<ConditionCert, String> {
    let name = ccs[0].name;
    let what = name.name();
    let verdict = if ccs.iter().any(|c| c.verdict == Verdict::Refuted) {
        Verdict::Refuted
    } else if ccs.iter().any(|c| c.verdict == Verdict::Inconclusive) {
        Verdict::Inconclusive
    } else {
        Verdict::Certified
    };
    let counterexample: Option<Counterexample> = ccs.iter().find_map(|c| c.counterexample.clone());
    let proof = match &ccs[0].proof {
        Proof::Cover { .. } => {
            let covers: Vec<&Cover> = ccs
                .iter()
                .map(|c| match &c.proof {
                    Proof::Cover { cover } => Ok(cover),
                    _ => Err(format!("{what}: the parts' proofs differ in kind")),
                })
                .collect::<Result<_, _>>()?;
            Proof::Cover {
                cover: merge_covers(&covers, depth, what)?,
            }
        }
        Proof::Levels { tau, .. } => {
            let mut discs = Vec::new();
            let mut circles = Vec::new();
            for c in ccs {
                match &c.proof {
                    Proof::Levels {
                        tau: t,
                        disc,
                        circle,
                        ..
                    } if t == tau => {
                        discs.push(disc);
                        circles.push(circle);
                    }
                    _ => return Err(format!("{what}: the parts separate the levels differently")),
                }
            }
            // The attained side and its circle point come from the part with the smallest one.
            let best = ccs
                .iter()
                .min_by(|a, b| {
                    a.margin
                        .map_or(f64::INFINITY, |m| m[1])
                        .total_cmp(&b.margin.map_or(f64::INFINITY, |m| m[1]))
                })
                .expect("parts");
            let outer_angle = match &best.proof {
                Proof::Levels { outer_angle, .. } => *outer_angle,
                _ => unreachable!(),
            };
            Proof::Levels {
                tau: *tau,
                outer_angle,
                disc: merge_covers(&discs, depth, "roa (inner disc)")?,
                circle: merge_covers(&circles, depth, "roa (outer circle)")?,
            }
        }
        other => other.clone(),
    };
    // Margins: the certified side from the merged leaves, the attained side the best part's.
    let (margin, witness) = if verdict != Verdict::Certified {
        (None, None)
    } else {
        let att = |pick_max: bool| {
            ccs.iter()
                .filter_map(|c| {
                    c.margin
                        .map(|m| (if pick_max { m[0] } else { m[1] }, c.witness))
                })
                .reduce(|a, b| {
                    if (pick_max && b.0 > a.0) || (!pick_max && b.0 < a.0) {
                        b
                    } else {
                        a
                    }
                })
        };
        match (&proof, name) {
            (
                Proof::Cover { cover },
                ConditionKind::Decrease | ConditionKind::ControllerDecrease,
            ) => {
                let hi = closed_bounds(cover).fold(f64::NEG_INFINITY, f64::max);
                let hi = (Interval::try_from((v_lo, v_lo)).unwrap_or(Interval::ENTIRE)
                    * Interval::try_from((hi, hi)).unwrap_or(Interval::ENTIRE))
                .sup();
                match att(true) {
                    Some((lo, w)) => (Some([lo.min(hi), hi]), w),
                    None => (None, None),
                }
            }
            (Proof::Cover { cover }, ConditionKind::Positivity) => {
                let lo = closed_bounds(cover).fold(f64::INFINITY, f64::min);
                match att(false) {
                    Some((hi, w)) => (Some([lo, hi.max(lo)]), w),
                    None => (None, None),
                }
            }
            (Proof::Levels { disc, circle, .. }, _) => {
                let b_in = closed_bounds(disc).fold(f64::NEG_INFINITY, f64::max);
                let b_out = closed_bounds(circle).fold(f64::INFINITY, f64::min);
                let lo = hi_of(b_in, b_out);
                match att(false) {
                    Some((hi, w)) => (Some([lo, hi.max(lo)]), w),
                    None => (None, None),
                }
            }
            _ => (ccs[0].margin, ccs[0].witness),
        }
    };
    Ok(ConditionCert {
        name,
        verdict,
        margin,
        witness,
        counterexample,
        proof,
    })
}

/// Merges the parts; every problem names the part's file.
pub fn merge(parts: &[(PathBuf, Certificate)]) -> Result<Certificate, InputError> {
    let err = |k: usize, p: String| InputError::whole(&parts[k].0, p);
    if parts.is_empty() {
        return Err(InputError::whole(
            &PathBuf::from("command line"),
            "no parts given",
        ));
    }
    let first = &parts[0].1;
    let Some(sh0) = first.shard else {
        return Err(err(
            0,
            "not a partial certificate (made without --shard)".into(),
        ));
    };
    let n = sh0.count as usize;
    let mut by_index: Vec<Option<usize>> = vec![None; n];
    for (k, (_, c)) in parts.iter().enumerate() {
        let Some(sh) = c.shard else {
            return Err(err(
                k,
                "not a partial certificate (made without --shard)".into(),
            ));
        };
        if let Some(why) = sh.invalid() {
            return Err(err(k, format!("is not a part of a split: {why}")));
        }
        if sh.count != sh0.count || sh.depth != sh0.depth {
            return Err(err(
                k,
                format!(
                    "is part {}/{} of another split (the first part is of {})",
                    sh.index, sh.count, sh0.count
                ),
            ));
        }
        if c.model.sha256 != first.model.sha256 {
            return Err(err(
                k,
                format!(
                    "is about another model (SHA-256 {}, the first part's is {})",
                    c.model.sha256, first.model.sha256
                ),
            ));
        }
        if c.parameters_sha256 != first.parameters_sha256 || c.parameters != first.parameters {
            return Err(err(k, "was made for other parameters".into()));
        }
        if c.controller != first.controller {
            return Err(err(k, "was made with another controller".into()));
        }
        let names: Vec<ConditionKind> = c.conditions.iter().map(|x| x.name).collect();
        if names != first.conditions.iter().map(|x| x.name).collect::<Vec<_>>() {
            return Err(err(k, "proves other conditions than the first part".into()));
        }
        let slot = by_index
            .get_mut(sh.index as usize - 1)
            .ok_or_else(|| err(k, format!("part index {} out of 1..={n}", sh.index)))?;
        if let Some(other) = slot {
            return Err(err(
                k,
                format!(
                    "is part {} again (also {})",
                    sh.index,
                    parts[*other].0.display()
                ),
            ));
        }
        *slot = Some(k);
    }
    let missing: Vec<String> = by_index
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| (i + 1).to_string())
        .collect();
    if !missing.is_empty() {
        return Err(InputError::whole(
            &parts[0].0,
            format!("parts {} of {n} are missing", missing.join(", ")),
        ));
    }
    let ordered: Vec<&Certificate> = by_index
        .iter()
        .map(|k| &parts[k.expect("all present")].1)
        .collect();
    let mut conditions = Vec::new();
    for (ci, _) in first.conditions.iter().enumerate() {
        let ccs: Vec<&ConditionCert> = ordered.iter().map(|c| &c.conditions[ci]).collect();
        conditions.push(
            merge_condition(&ccs, sh0.depth, first.parameters.speed.lo).map_err(|e| err(0, e))?,
        );
    }
    let verdict = Verdict::worst(conditions.iter().map(|c| c.verdict));
    Ok(Certificate {
        conditions,
        verdict,
        shard: None,
        ..first.clone()
    })
}
