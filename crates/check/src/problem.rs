//! What an audit found wrong, typed: the step that failed ([`Place`]) and how ([`Fault`]).
//! `Display` gives the one-line message the CLI prints; the JSON report carries the typed
//! fields and that message.

use clfcert_cert::{Box2, ConditionKind, LinearController, Verdict};
use serde::{Deserialize, Serialize, Serializer};
use std::fmt;

/// Where in the certificate a check failed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "step", rename_all = "snake_case")]
pub enum Place {
    /// The checker's own arithmetic (this process's floating-point environment).
    Checker,
    /// The binding to the model file.
    Model,
    /// The binding to the parameters (the vehicle file and the flags).
    Parameters,
    /// The binding to the controller.
    Controller,
    /// The claim and the conditions it needs.
    Claim,
    /// The overall verdict.
    Verdict,
    /// The enclosure of V(0).
    V0,
    /// A condition's record (verdict, margin, counterexample, proof kind).
    Condition { condition: ConditionKind },
    /// A cover as a whole (its root, its split string): `cover` names it, e.g. `decrease`,
    /// `roa (inner disc)`, `figure beta_star`.
    Cover { cover: String },
    /// One leaf of a cover, by its index in the cover and its box.
    Leaf {
        cover: String,
        index: usize,
        b: Box2,
    },
    /// A certified figure of `analyze --certificate`.
    Figure { name: String },
    /// The mission section (`audit --path`).
    Mission,
}

/// What a leaf failed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum LeafFault {
    /// A closed leaf carries no bound.
    NoBound,
    /// The stated bound is not on the right side of the claim's level.
    BoundNotStrict { bound: f64, level: f64, above: bool },
    /// The checker's own enclosure does not confirm the bound (at curvature `kappa`).
    NotConfirmed {
        bound: f64,
        checker: f64,
        kappa: Option<f64>,
        above: bool,
    },
    /// An `outside` leaf is not proved disjoint from the set.
    NotDisjoint,
    /// A leaf left to another shard that is not an initial box of another part of the
    /// certificate's split proof (or any such leaf in a whole certificate, or in a figure).
    ShardInWhole,
    /// A leaf closed by z3 that does not re-check: the reason.
    Smt { reason: String },
}

/// How a check failed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "fault", rename_all = "snake_case")]
pub enum Fault {
    /// This process's binary64 arithmetic is not round-to-nearest with gradual underflow
    /// (`ival::arithmetic_is_ieee`), which every enclosure of the checker assumes.
    Arithmetic,
    /// The model file's SHA-256 is not the certificate's.
    ModelHash { file: String, certified: String },
    /// The parameters (vehicle file and flags) are not the certificate's.
    Parameters {
        given: String,
        given_sha256: String,
        certified: String,
        certified_sha256: String,
    },
    /// The controller given is not the certificate's.
    Controller {
        certified: Option<LinearController>,
        given: Option<LinearController>,
    },
    /// The certificate's parameters break an invariant of valid parameters.
    InvalidParameters { field: String, problem: String },
    /// A condition is listed twice.
    Duplicate { condition: ConditionKind },
    /// A condition the claim needs is not in the certificate.
    Missing { condition: ConditionKind },
    /// A condition in the certificate that its claim does not name.
    Unclaimed { condition: ConditionKind },
    /// The claim names no condition.
    EmptyClaim,
    /// The stated verdict is not the worst of the conditions'.
    VerdictMismatch { claimed: Verdict, computed: Verdict },
    /// The recorded V(0) does not contain the checker's enclosure.
    V0 {
        recorded: [f64; 2],
        computed: [f64; 2],
    },
    /// A counterexample the checker cannot confirm.
    Counterexample { state: [f64; 2], why: String },
    /// Claimed refuted, with no counterexample.
    NoCounterexample,
    /// Claimed certified with no proof, or a proof of another kind.
    Proof { why: String },
    /// Claimed certified with leaves left open.
    OpenLeaves { open: usize },
    /// A cover's root does not contain the set's square.
    Root { root: Box2, radius: f64 },
    /// The split string does not rebuild the listed leaves.
    Splits { why: String },
    /// A leaf.
    Leaf(LeafFault),
    /// The margin is not implied by the leaves and the witness.
    Margin { why: String },
    /// No controller to check a controller condition against.
    NoController,
    /// A figure's end does not follow from its proofs.
    Figure { why: String },
    /// A mission claim does not follow.
    Mission { why: String },
}

/// One thing an audit found wrong.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct Problem {
    pub at: Place,
    pub fault: Fault,
}

impl Problem {
    pub fn new(at: Place, fault: Fault) -> Problem {
        Problem { at, fault }
    }
}

impl Place {
    /// True for the binding of the certificate to its inputs (model, parameters,
    /// controller): when one fails, the proofs are about something else and are not checked.
    pub fn is_binding(&self) -> bool {
        matches!(
            self,
            Place::Checker | Place::Model | Place::Parameters | Place::Controller
        )
    }
}

impl Serialize for Problem {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Wire<'a> {
            at: &'a Place,
            fault: &'a Fault,
            message: String,
        }
        Wire {
            at: &self.at,
            fault: &self.fault,
            message: self.to_string(),
        }
        .serialize(s)
    }
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Place::Checker => f.write_str("checker"),
            Place::Model => f.write_str("model"),
            Place::Parameters => f.write_str("parameters"),
            Place::Controller => f.write_str("controller"),
            Place::Claim => f.write_str("claim"),
            Place::Verdict => f.write_str("verdict"),
            Place::V0 => f.write_str("V0"),
            Place::Condition { condition } => f.write_str(condition.name()),
            Place::Cover { cover } => f.write_str(cover),
            Place::Leaf { cover, index, b } => write!(
                f,
                "{cover}: leaf {index} (d in [{}, {}], theta in [{}, {}])",
                b.d.lo, b.d.hi, b.t.lo, b.t.hi
            ),
            Place::Figure { name } => write!(f, "figure {name}"),
            Place::Mission => f.write_str("mission"),
        }
    }
}

impl fmt::Display for LeafFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let side = |above: bool| if above { "above" } else { "below" };
        match self {
            LeafFault::NoBound => f.write_str("closed leaf without a bound"),
            LeafFault::BoundNotStrict {
                bound,
                level,
                above,
            } => write!(f, "bound {bound} is not {} {level}", side(*above)),
            LeafFault::NotConfirmed {
                bound,
                checker,
                kappa: Some(k),
                ..
            } => write!(
                f,
                "at kappa = {k} the checker bounds the quantity by {checker}, not by {bound}"
            ),
            LeafFault::NotConfirmed {
                bound,
                checker,
                kappa: None,
                above,
            } => {
                let (op, rel) = if *above { (">=", ">=") } else { ("<=", "<=") };
                write!(
                    f,
                    "V {op} {bound} not confirmed (checker: V {rel} {checker})"
                )
            }
            LeafFault::NotDisjoint => f.write_str("not proved disjoint from the set"),
            LeafFault::ShardInWhole => f.write_str(
                "a leaf left to another shard that is not an initial box another part owns",
            ),
            LeafFault::Smt { reason } => f.write_str(reason),
        }
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fault::Arithmetic => f.write_str(
                "this process's floating-point arithmetic is not IEEE 754 binary64 round-to-nearest with gradual underflow (a library loaded into it may have set flush-to-zero, denormals-are-zero or another rounding mode); the checker's enclosures assume it, so nothing was checked",
            ),
            Fault::ModelHash { file, certified } => write!(
                f,
                "the model file's SHA-256 {file} differs from the certificate's {certified} (a different or edited model)"
            ),
            Fault::Parameters {
                given,
                given_sha256,
                certified,
                certified_sha256,
            } => write!(
                f,
                "the vehicle file gives {given} (SHA-256 {given_sha256}), the certificate was made for {certified} (SHA-256 {certified_sha256})"
            ),
            Fault::Controller { certified, given } => write!(
                f,
                "the certificate records the controller {certified:?}, the model and flags give {given:?}"
            ),
            Fault::InvalidParameters { field, problem } => {
                write!(
                    f,
                    "the certificate's parameters are invalid: {field}: {problem}"
                )
            }
            Fault::Duplicate { condition } => {
                write!(f, "condition {} is listed twice", condition.name())
            }
            Fault::Missing { condition } => write!(
                f,
                "condition {} missing: the claim needs it",
                condition.name()
            ),
            Fault::Unclaimed { condition } => {
                write!(f, "condition {} is not part of the claim", condition.name())
            }
            Fault::EmptyClaim => f.write_str("the claim names no condition: it certifies nothing"),
            Fault::VerdictMismatch { claimed, computed } => {
                write!(f, "claimed {claimed} but the conditions give {computed}")
            }
            Fault::V0 { recorded, computed } => write!(
                f,
                "recorded [{}, {}] does not contain V(0) in [{}, {}]",
                recorded[0], recorded[1], computed[0], computed[1]
            ),
            Fault::Counterexample { state, why } => write!(f, "counterexample {state:?}: {why}"),
            Fault::NoCounterexample => f.write_str("claimed refuted without a counterexample"),
            Fault::Proof { why } => f.write_str(why),
            Fault::OpenLeaves { open } => write!(f, "claimed certified with {open} open leaves"),
            Fault::Root { root, radius } => write!(
                f,
                "root {root:?} does not contain the square [-{radius}, {radius}]^2"
            ),
            Fault::Splits { why } => f.write_str(why),
            Fault::Leaf(l) => l.fmt(f),
            Fault::Margin { why } => f.write_str(why),
            Fault::NoController => f.write_str("no controller to check against"),
            Fault::Figure { why } => f.write_str(why),
            Fault::Mission { why } => f.write_str(why),
        }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.at, self.fault)
    }
}
