//! The certificate: a versioned JSON record of what was proved, checkable without the search
//! by [`crate::checker`] (`clfcert audit`). Specified in `docs/certificate.md`.
//!
//! It binds to the exact model file (SHA-256 of its bytes) and parameters (SHA-256 of their
//! canonical JSON), states each condition's verdict and margin, and stores the proof: for a
//! cover, the root box, the split directions in pre-order and every leaf with what closed
//! it. The leaves partition the root exactly (binary64 midpoints), so the checker rebuilds
//! the boxes from the split string alone and compares.

use crate::bnb::{Counterexample, Method, Search};
use crate::certify::{Evidence, Outcome};
use crate::conditions::{ConditionKind, Setup};
use crate::error::Error;
use crate::model::{LinearController, Model};
use crate::region::Box2;
use crate::vehicle::Params;
use crate::verdict::Verdict;
use serde::{Deserialize, Serialize};
use std::path::Path;

pub const FORMAT: &str = "clfcert-certificate";
pub const FORMAT_VERSION: u32 = 1;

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

impl Cover {
    pub fn from_search(s: &Search) -> Cover {
        let leaves = s
            .tree
            .leaves()
            .into_iter()
            .map(|l| Leaf {
                b: l.b,
                by: l.by,
                bound: matches!(l.by, Method::Interval | Method::MeanValue | Method::Smt)
                    .then_some(l.bound),
                smt: s.tree.smt.get(&l.node).cloned().unwrap_or_default(),
            })
            .collect();
        Cover {
            root: s.tree.boxes[0],
            splits: s.tree.splits(),
            leaves,
        }
    }
}

/// The proof of one condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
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
    pub verdict: Verdict,
    /// V(0) enclosed.
    pub v0: [f64; 2],
    pub conditions: Vec<ConditionCert>,
    /// Present in a partial certificate (`certify --shard K/N`): which part it proves. Its
    /// verdicts are about the part; `clfcert merge` joins the parts into a whole certificate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<crate::bnb::Shard>,
    /// The certified figures of `clfcert analyze --certificate`, each with its proofs.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub figures: Vec<FigureCert>,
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
    pub start_pose: crate::path::Pose,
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
    pub limit: crate::mission::Limit,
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
    Decrease {
        tan_steer: Option<f64>,
        kappas: Vec<f64>,
        below: f64,
        cap: Option<f64>,
    },
    /// V > level on cover ∩ set.
    Above {
        set: crate::region::Shape,
        level: f64,
    },
    /// V < level on cover ∩ set.
    Below {
        set: crate::region::Shape,
        level: f64,
    },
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
    pub sound: crate::analyze::Sound,
    pub proofs: Vec<ClaimProof>,
}

impl Certificate {
    pub fn new(model: &Model, setup: &Setup, outcome: &Outcome) -> Certificate {
        let conditions = outcome
            .conditions
            .iter()
            .map(|c| ConditionCert {
                name: c.kind,
                verdict: c.verdict,
                margin: c.margin,
                witness: c.witness,
                counterexample: c.counterexample.clone(),
                proof: match &c.evidence {
                    Evidence::Cover(s) => Proof::Cover {
                        cover: Cover::from_search(s),
                    },
                    Evidence::Levels {
                        tau,
                        outer_angle,
                        disc,
                        circle,
                    } => Proof::Levels {
                        tau: *tau,
                        outer_angle: *outer_angle,
                        disc: Cover::from_search(disc),
                        circle: Cover::from_search(circle),
                    },
                    Evidence::Bound { upper } => Proof::Bound { upper: *upper },
                    Evidence::None => Proof::None,
                },
            })
            .collect();
        Certificate {
            format: FORMAT.into(),
            format_version: FORMAT_VERSION,
            tool: format!("clfcert {}", env!("CARGO_PKG_VERSION")),
            model: ModelBinding {
                file: model
                    .path
                    .file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                sha256: model.sha256.clone(),
                network: model.network.describe(),
            },
            parameters: setup.params.clone(),
            parameters_sha256: setup.params.sha256(),
            controller: setup.controller,
            verdict: outcome.verdict,
            v0: outcome.v0,
            conditions,
            shard: outcome.shard,
            figures: vec![],
            mission: None,
        }
    }

    /// The condition named `k`, if recorded.
    pub fn condition(&self, k: ConditionKind) -> Option<&ConditionCert> {
        self.conditions.iter().find(|c| c.name == k)
    }

    /// JSON text: pretty at the top, one line per leaf.
    pub fn to_json(&self) -> String {
        let v = serde_json::to_value(self).expect("certificate serializes");
        let mut out = String::new();
        write_json(&v, 0, &mut out);
        out.push('\n');
        out
    }

    /// Parses a certificate; `path` names it in messages.
    pub fn parse(path: &Path, text: &str) -> Result<Certificate, crate::error::InputError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let c: Certificate = serde_path_to_error::deserialize(de).map_err(|e| {
            crate::error::InputError::at(
                path,
                format!("line {}: {}", e.inner().line(), e.path()),
                e.inner().to_string(),
            )
        })?;
        if c.format != FORMAT {
            return Err(crate::error::InputError::at(
                path,
                "format",
                format!("{:?} is not a clfcert certificate", c.format),
            ));
        }
        if c.format_version != FORMAT_VERSION {
            return Err(crate::error::InputError::at(
                path,
                "format_version",
                format!(
                    "version {} is not supported (this clfcert reads version {FORMAT_VERSION})",
                    c.format_version
                ),
            ));
        }
        Ok(c)
    }

    pub fn load(path: &Path) -> Result<Certificate, crate::error::InputError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| crate::error::InputError::whole(path, format!("cannot read: {e}")))?;
        Certificate::parse(path, &text)
    }
}

/// Pretty JSON where arrays of scalars and small objects (leaves) stay on one line.
fn write_json(v: &serde_json::Value, indent: usize, out: &mut String) {
    use serde_json::Value;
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
                write_json(x, indent + 1, out);
                out.push_str(if i + 1 < m.len() { ",\n" } else { "\n" });
            }
            out.push_str(&"  ".repeat(indent));
            out.push('}');
        }
        Value::Array(a) if !flat(v) => {
            out.push_str("[\n");
            for (i, x) in a.iter().enumerate() {
                out.push_str(&"  ".repeat(indent + 1));
                write_json(x, indent + 1, out);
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

/// Writes `bytes` to `path` atomically (a temporary file in the same directory, synced to
/// disk, then a rename), so a crash or a power loss never leaves half a file; the temporary
/// file is removed when anything fails.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let err = |source| Error::Write {
        path: path.to_path_buf(),
        source,
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let written = (|| {
        use std::io::Write;
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    written.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(e)
    })
}
