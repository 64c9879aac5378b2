//! The certificate: a versioned JSON record of what was proved, checkable without the search
//! by the independent checker (`clfcert audit`). Specified in `docs/certificate.md`.
//!
//! It binds to the exact model file (SHA-256 of its bytes) and parameters (SHA-256 of their
//! canonical JSON), states each condition's verdict and margin, and stores the proof: for a
//! cover, the root box, the split directions in pre-order and every leaf with what closed
//! it. The leaves partition the root exactly (binary64 midpoints), so the checker rebuilds
//! the boxes from the split string alone and compares.

use crate::condition::{Claim, ConditionKind};
use crate::geometry::{Box2, Pose, Shape};
use crate::params::{Disturbance, Params};
use crate::verdict::Verdict;
use serde::{Deserialize, Serialize};

pub const FORMAT: &str = "clfcert-certificate";
pub const FORMAT_VERSION: u32 = 2;

/// How a leaf was closed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Natural interval extension over the (contracted) box.
    Interval,
    /// Mean-value (centred) form around the box centre.
    MeanValue,
    /// An SMT query (z3) proved that box ∩ set holds no violation; the queries are kept.
    Smt,
    /// Proved disjoint from the set.
    Outside,
    /// Not closed (budget or minimum width reached).
    Open,
    /// Left to another shard of a split proof (`certify --shard K/N`); only in partial
    /// certificates, replaced by `clfcert merge`.
    Shard,
}

impl Method {
    /// True for the methods that close a leaf with a proved bound.
    pub fn closes(self) -> bool {
        matches!(self, Method::Interval | Method::MeanValue | Method::Smt)
    }
}

/// A point where a condition provably fails, with the enclosure that shows it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Counterexample {
    pub state: [f64; 2],
    /// Enclosure of the violated quantity at the state (lies on the wrong side).
    pub value: [f64; 2],
    /// The parameter corner where it fails, in words (e.g. `kappa = 0.4, L = 0.3`).
    pub at: String,
    /// For the ROA condition: the angle φ of the outer-circle point r_out·(cos φ, sin φ)
    /// whose V is at most the V at `state`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub circle_angle: Option<f64>,
}

/// One part of a proof split across machines: part `index` (1-based) of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
    /// The initial cover: the root split `depth` times, alternating d and θ (2^depth boxes,
    /// numbered in pre-order); box i belongs to part (i mod count) + 1.
    pub depth: u32,
}

impl Shard {
    /// Part `index` of `count`, with an initial cover of at least 4·count boxes (and 16).
    pub fn new(index: u32, count: u32) -> Shard {
        let depth = (32 - (count.max(1).saturating_mul(4) - 1).leading_zeros()).max(4);
        Shard {
            index,
            count,
            depth,
        }
    }

    /// True when initial box `initial_box` (pre-order) belongs to this part (never for a
    /// shard that is [`Shard::invalid`]).
    pub fn owns(&self, initial_box: usize) -> bool {
        self.count != 0 && initial_box as u32 % self.count + 1 == self.index
    }

    /// Why this is not a part that [`Shard::new`] makes (1 ≤ index ≤ count, and the initial
    /// depth of `count` parts), if it is not. A smaller depth would let one `shard` leaf
    /// stand for a larger box than a part leaves to the others (a review, 2026-12-25: depth
    /// 0 made the whole domain one leaf "left to another part").
    pub fn invalid(&self) -> Option<String> {
        if !(1..=self.count).contains(&self.index) {
            return Some(format!(
                "part {} of {} is not one of 1..={}",
                self.index, self.count, self.count
            ));
        }
        let depth = Shard::new(self.index, self.count).depth;
        (self.depth != depth).then(|| {
            format!(
                "the initial depth {} is not that of a split into {} parts ({depth})",
                self.depth, self.count
            )
        })
    }
}

/// The linear steering law u = k·x = k₁ d_e + k₂ θ_e learned with the CLF (the paper's DLC).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearController {
    pub k: [f64; 2],
}

/// Which end of a figure's enclosure is certified.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sound {
    /// `value[0]` is a proved lower bound; `value[1]` is attained (at `witness`).
    Lower,
    /// `value[1]` is a proved upper bound; `value[0]` is attained.
    Upper,
}

/// The curvature limit a mission relies on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Limit {
    /// `vehicle`: the vehicle file's curvature range covers the path (the base certificate
    /// applies as is); `direct`: D < 0 proved for |κ| ≤ value on S_{c_m} ∩ A; `exact`: the
    /// exact form of Prop. 1 on S_{c_m} ∩ A.
    pub kind: String,
    /// Strict bound: |κ| < value (1/m); for `vehicle`, the range's magnitude.
    pub value: f64,
    /// The controller the guarantee assumes.
    pub controller: String,
}

/// The model a certificate is about.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelBinding {
    /// The file name as given (informational).
    pub file: String,
    /// SHA-256 of the file's bytes (binding).
    pub sha256: String,
    /// e.g. `2-6-1 tanh` (informational).
    pub network: String,
}

/// One leaf of a cover.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Leaf {
    /// [d_lo, d_hi, θ_lo, θ_hi].
    pub b: Box2,
    pub by: Method,
    /// The bound proved on the leaf (the condition's quantity; see docs/certificate.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bound: Option<f64>,
    /// For `by: "smt"`: the SMT-LIB 2 queries (one per curvature endpoint for decrease), each
    /// of which z3 answered `unsat`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub smt: Vec<String>,
}

/// A cover of a set by the leaves of a binary split tree.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cover {
    pub root: Box2,
    /// Pre-order: `d` / `t` = split at the midpoint of that dimension, `.` = a leaf.
    pub splits: String,
    pub leaves: Vec<Leaf>,
}

/// The proof of one condition.
/// Read in one pass by `read::ProofFields` (the derived reader of a tagged enum would
/// buffer every leaf); written as derived.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(
    tag = "kind",
    rename_all = "snake_case",
    try_from = "crate::read::ProofFields"
)]
pub enum Proof {
    /// Every leaf of `cover` closed or outside the set.
    Cover { cover: Cover },
    /// V < tau on the inner disc (every `disc` leaf), V > tau on the outer circle;
    /// `outer_angle` φ: the circle point r_out·(cos φ, sin φ) of the margin's attained side.
    Levels {
        tau: f64,
        outer_angle: f64,
        disc: Cover,
        circle: Cover,
    },
    /// r_out·‖k‖ ≤ `upper` ≤ max_steer.
    Bound { upper: f64 },
    /// No proof (refuted by a point, or not attempted).
    None,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionCert {
    pub name: ConditionKind,
    pub verdict: Verdict,
    #[serde(default)]
    pub margin: Option<[f64; 2]>,
    /// The point attaining the margin's attained side.
    #[serde(default)]
    pub witness: Option<[f64; 2]>,
    #[serde(default)]
    pub counterexample: Option<Counterexample>,
    pub proof: Proof,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Certificate {
    pub format: String,
    pub format_version: u32,
    /// `clfcert <version>` that wrote it.
    pub tool: String,
    pub model: ModelBinding,
    pub parameters: Params,
    pub parameters_sha256: String,
    #[serde(default)]
    pub controller: Option<LinearController>,
    /// What the certificate certifies (the conditions it needs must all be present and
    /// proved for the verdict to be `certified`).
    pub claim: Claim,
    pub verdict: Verdict,
    /// V(0) enclosed.
    pub v0: [f64; 2],
    pub conditions: Vec<ConditionCert>,
    /// Present in a partial certificate (`certify --shard K/N`): which part it proves. Its
    /// verdicts are about the part; `clfcert merge` joins the parts into a whole certificate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// The certified figures of `clfcert analyze --certificate`, each with its proofs.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub figures: Vec<FigureCert>,
    /// The sampling period of `analyze --dt` and the rise ε of V over one period from the
    /// inner disc: the `steady_sampled.*` figures are the extents of S_{β_in + ε}, and the
    /// audit recomputes its own bound on ε.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampling: Option<Sampling>,
    /// Present in a mission certificate (`clfcert mission --certificate`): the path, start
    /// and funnel the figures were computed for; `audit --path` re-checks it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mission: Option<MissionCert>,
}

/// A sampling period and the proved rise ε of V over one period from the inner disc.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sampling {
    pub dt: f64,
    pub epsilon: f64,
}

/// The mission section of a certificate (docs/certificate.md, "Missions"). The runtime
/// monitor guards the level `c_m` recorded here: the level the obstacle clearance was
/// computed for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionCert {
    /// The path file's name when the certificate was written (informational).
    pub path_file: String,
    /// SHA-256 of the path file's bytes.
    pub path_sha256: String,
    pub start_pose: Pose,
    /// Arc length of the start's foot point on the path.
    pub start_s: f64,
    /// Box of (d_e, θ_e) of the start (the projection widened by its error bound).
    pub start_state: Box2,
    /// V over the start box, enclosed.
    pub c0: [f64; 2],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampling: Option<Sampling>,
    /// The funnel's level: S_{c_m} is invariant and holds the state for the whole mission.
    pub c_m: f64,
    /// Enclosure of the path's curvature (1/m).
    pub curvature: [f64; 2],
    pub limit: Limit,
    /// The funnel's half-widths to the left and right of the path, body included (m).
    pub left: f64,
    pub right: f64,
}

/// What one cover of a figure's proof states (docs/certificate.md, "Figures").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FigureClaim {
    /// D̃ < `below` on cover ∩ A (∩ {V ≤ cap}) for every κ in `kappas`, at the largest
    /// wheelbase, with steering authority tan_steer / L_max (`None`: tan(max_steer) / L_max).
    /// `disturbance`: the bounds the decrease withstands (`None`: the vehicle's). `set`:
    /// the set instead of A (the inner disc, for the ultimate bound); `floor`: restrict it
    /// to {V ≥ floor}.
    Decrease {
        tan_steer: Option<f64>,
        kappas: Vec<f64>,
        below: f64,
        cap: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        disturbance: Option<Disturbance>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        set: Option<Shape>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        floor: Option<f64>,
    },
    /// V > level on cover ∩ set.
    Above { set: Shape, level: f64 },
    /// V < level on cover ∩ set.
    Below { set: Shape, level: f64 },
}

/// A claim and the cover that proves it (the cover's root may be any box).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClaimProof {
    pub claim: FigureClaim,
    pub cover: Cover,
}

/// A certified figure: its enclosure, which end is proved, and the proofs of that end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureCert {
    /// e.g. `beta_star`, `u_req.tan`, `roa.d.max`, `curvature.direct.A` (docs/certificate.md).
    pub name: String,
    pub value: [f64; 2],
    pub sound: Sound,
    pub proofs: Vec<ClaimProof>,
}

impl Certificate {
    /// The condition named `k`, if recorded.
    pub fn condition(&self, k: ConditionKind) -> Option<&ConditionCert> {
        self.conditions.iter().find(|c| c.name == k)
    }

    /// JSON text: pretty at the top, one line per leaf. The leaves are written straight
    /// from the values (never as a JSON tree in memory), so writing a certificate takes
    /// little more memory than the certificate itself.
    pub fn to_json(&self) -> String {
        let (skeleton, leaves) = self.skeleton();
        let v = serde_json::to_value(&skeleton).expect("certificate serializes");
        let mut out = String::new();
        write_json(&v, 0, &mut out, &mut leaves.into_iter());
        out.push('\n');
        out
    }

    /// The certificate with every cover's leaves taken out, and those leaves, in the order
    /// the covers are serialized (conditions, then figures).
    fn skeleton(&self) -> (Certificate, Vec<&[Leaf]>) {
        let mut leaves: Vec<&[Leaf]> = Vec::new();
        let strip = |c: &Cover| Cover {
            root: c.root,
            splits: c.splits.clone(),
            leaves: vec![],
        };
        let mut sk = self.shallow();
        for c in &self.conditions {
            let proof = match &c.proof {
                Proof::Cover { cover } => {
                    leaves.push(&cover.leaves);
                    Proof::Cover {
                        cover: strip(cover),
                    }
                }
                Proof::Levels {
                    tau,
                    outer_angle,
                    disc,
                    circle,
                } => {
                    leaves.push(&disc.leaves);
                    leaves.push(&circle.leaves);
                    Proof::Levels {
                        tau: *tau,
                        outer_angle: *outer_angle,
                        disc: strip(disc),
                        circle: strip(circle),
                    }
                }
                other => other.clone(),
            };
            sk.conditions.push(ConditionCert {
                name: c.name,
                verdict: c.verdict,
                margin: c.margin,
                witness: c.witness,
                counterexample: c.counterexample.clone(),
                proof,
            });
        }
        for f in &self.figures {
            let proofs = f
                .proofs
                .iter()
                .map(|p| {
                    leaves.push(&p.cover.leaves);
                    ClaimProof {
                        claim: p.claim.clone(),
                        cover: strip(&p.cover),
                    }
                })
                .collect();
            sk.figures.push(FigureCert {
                name: f.name.clone(),
                value: f.value,
                sound: f.sound,
                proofs,
            });
        }
        (sk, leaves)
    }

    /// Everything but the conditions and figures (which hold the covers).
    fn shallow(&self) -> Certificate {
        Certificate {
            format: self.format.clone(),
            format_version: self.format_version,
            tool: self.tool.clone(),
            model: self.model.clone(),
            parameters: self.parameters.clone(),
            parameters_sha256: self.parameters_sha256.clone(),
            controller: self.controller,
            claim: self.claim.clone(),
            verdict: self.verdict,
            v0: self.v0,
            conditions: vec![],
            shard: self.shard,
            figures: vec![],
            sampling: self.sampling,
            mission: self.mission.clone(),
        }
    }

    /// Parses a certificate's JSON text: a [`CertError`] names the line and the field.
    pub fn parse(text: &str) -> Result<Certificate, CertError> {
        // The plain parse first: it accepts exactly what the path-tracking one below
        // accepts, and it alone is 0.44 ms on a 75 KB certificate where the header's pass
        // and the tracking parse took 0.8 ms. A failure, or another format, goes that long
        // way, which names the place.
        let de = &mut serde_json::Deserializer::from_str(text);
        if let Ok(c) = Certificate::deserialize(de) {
            if c.format == FORMAT && c.format_version == FORMAT_VERSION {
                return Ok(c);
            }
        }
        header(text)?;
        let de = &mut serde_json::Deserializer::from_str(text);
        let c: Certificate = serde_path_to_error::deserialize(de).map_err(|e| CertError {
            at: format!("line {}: {}", e.inner().line(), e.path()),
            problem: e.inner().to_string(),
        })?;
        Ok(c)
    }
}

/// Checks the format name and version before the body is read, so that an older or
/// foreign file gets that message rather than a missing field.
fn header(text: &str) -> Result<(), CertError> {
    #[derive(Deserialize)]
    struct Header {
        format: Option<String>,
        format_version: Option<u32>,
    }
    let Ok(h) = serde_json::from_str::<Header>(text) else {
        return Ok(()); // the full parse names the syntax error
    };
    let err = |at: &str, problem: String| {
        Err(CertError {
            at: at.into(),
            problem,
        })
    };
    match (h.format.as_deref(), h.format_version) {
        (Some(f), _) if f != FORMAT => err("format", format!("{f:?} is not a clfcert certificate")),
        (Some(_), Some(v)) if v != FORMAT_VERSION => err(
            "format_version",
            format!(
                "version {v} is not supported (this clfcert reads version {FORMAT_VERSION}; \
                 re-run the command that wrote the certificate)"
            ),
        ),
        _ => Ok(()),
    }
}

/// Why a text is not a certificate of this format: where (a line and a field path) and what.
#[derive(Clone, Debug, PartialEq)]
pub struct CertError {
    pub at: String,
    pub problem: String,
}

impl std::fmt::Display for CertError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.at, self.problem)
    }
}

impl std::error::Error for CertError {}

/// Pretty JSON where arrays of scalars and small objects (leaves) stay on one line.
fn write_json<'a>(
    v: &serde_json::Value,
    indent: usize,
    out: &mut String,
    leaves: &mut impl Iterator<Item = &'a [Leaf]>,
) {
    use serde_json::Value;
    let pad = |n: usize| "  ".repeat(n);
    if let Value::Object(m) = v {
        if m.len() == 3 && m.contains_key("root") && m.contains_key("splits") {
            // A cover: its root and split string, then its leaves one per line.
            out.push_str("{\n");
            for k in ["root", "splits"] {
                out.push_str(&format!("{}\"{k}\": {},\n", pad(indent + 1), m[k]));
            }
            out.push_str(&format!("{}\"leaves\": [", pad(indent + 1)));
            let list = leaves.next().unwrap_or_default();
            for (i, l) in list.iter().enumerate() {
                out.push_str(if i == 0 { "\n" } else { ",\n" });
                out.push_str(&pad(indent + 2));
                out.push_str(&serde_json::to_string(l).expect("leaf"));
            }
            if !list.is_empty() {
                out.push('\n');
                out.push_str(&pad(indent + 1));
            }
            out.push_str("]\n");
            out.push_str(&pad(indent));
            out.push('}');
            return;
        }
    }
    let flat = |v: &Value| match v {
        Value::Array(a) => a
            .iter()
            .all(|x| !x.is_object() && !x.is_array() || is_small(x)),
        Value::Object(_) => is_small(v),
        _ => true,
    };
    match v {
        Value::Object(m) if !flat(v) => {
            out.push_str("{\n");
            for (i, (k, x)) in m.iter().enumerate() {
                out.push_str(&"  ".repeat(indent + 1));
                out.push_str(&serde_json::to_string(k).expect("key"));
                out.push_str(": ");
                write_json(x, indent + 1, out, leaves);
                out.push_str(if i + 1 < m.len() { ",\n" } else { "\n" });
            }
            out.push_str(&"  ".repeat(indent));
            out.push('}');
        }
        Value::Array(a) if !flat(v) => {
            out.push_str("[\n");
            for (i, x) in a.iter().enumerate() {
                out.push_str(&"  ".repeat(indent + 1));
                write_json(x, indent + 1, out, leaves);
                out.push_str(if i + 1 < a.len() { ",\n" } else { "\n" });
            }
            out.push_str(&"  ".repeat(indent));
            out.push(']');
        }
        _ => out.push_str(&serde_json::to_string(v).expect("value")),
    }
}

/// An object of scalars and scalar arrays (a leaf, a box, a counterexample).
fn is_small(v: &serde_json::Value) -> bool {
    use serde_json::Value;
    match v {
        Value::Object(m) => {
            m.len() <= 4
                && m.values().all(|x| match x {
                    Value::Array(a) => a.iter().all(|y| !y.is_object() && !y.is_array()),
                    Value::Object(_) => false,
                    _ => true,
                })
        }
        Value::Array(a) => a.iter().all(|y| !y.is_object() && !y.is_array()),
        _ => true,
    }
}
