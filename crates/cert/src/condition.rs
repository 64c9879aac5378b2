//! The conditions clfcert proves and the named claims built from them (docs/math.md,
//! "The CLF conditions" and "Level sets").

use serde::{Deserialize, Serialize};

/// A condition clfcert can prove about a CLF on the Lyapunov region A.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConditionKind {
    /// D(x, κ) < 0 on A: some admissible steering decreases V.
    Decrease,
    /// V > 0 on A (the paper's positivity).
    Positivity,
    /// β_in < β*: the level sets between them are invariant (docs/math.md, "Level sets").
    Roa,
    /// |k·x| ≤ u_max on A for the learned linear law.
    ControllerBound,
    /// ∇V·f(x, k·x) < 0 on A for the learned linear law.
    ControllerDecrease,
}

impl ConditionKind {
    pub const ALL: [ConditionKind; 5] = [
        ConditionKind::Decrease,
        ConditionKind::Positivity,
        ConditionKind::Roa,
        ConditionKind::ControllerBound,
        ConditionKind::ControllerDecrease,
    ];

    pub fn name(&self) -> &'static str {
        match self {
            ConditionKind::Decrease => "decrease",
            ConditionKind::Positivity => "positivity",
            ConditionKind::Roa => "roa",
            ConditionKind::ControllerBound => "controller_bound",
            ConditionKind::ControllerDecrease => "controller_decrease",
        }
    }

    pub fn from_name(s: &str) -> Option<ConditionKind> {
        ConditionKind::ALL.into_iter().find(|k| k.name() == s)
    }

    /// What the condition states, for reports.
    pub fn statement(&self) -> &'static str {
        match self {
            ConditionKind::Decrease => "max over A of D(x,k) < 0 (some |u| <= u_max decreases V)",
            ConditionKind::Positivity => "min over A of V > 0",
            ConditionKind::Roa => "beta_in = max V on |x| <= r_in  <  beta* = min V on |x| = r_out",
            ConditionKind::ControllerBound => "max over A of |k.x| <= u_max (unsaturated law)",
            ConditionKind::ControllerDecrease => "max over A of grad V . f(x, k.x) < 0",
        }
    }

    /// The unit of the margin.
    pub fn margin_meaning(&self) -> &'static str {
        match self {
            ConditionKind::Decrease => "max_A D (slowest speed), must be < 0",
            ConditionKind::Positivity => "min_A V, must be > 0",
            ConditionKind::Roa => "beta* - beta_in, must be > 0",
            ConditionKind::ControllerBound => "u_max - max_A |k.x| (rad), must be >= 0",
            ConditionKind::ControllerDecrease => {
                "max_A grad V . f(x, k.x) (slowest speed), must be < 0"
            }
        }
    }

    fn list(names: &str) -> Result<Vec<ConditionKind>, String> {
        names
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| {
                ConditionKind::from_name(s).ok_or_else(|| {
                    format!(
                        "unknown condition {s:?} (known: {})",
                        ConditionKind::ALL.map(|k| k.name()).join(", ")
                    )
                })
            })
            .collect()
    }
}

/// What a certificate certifies: a named claim, and through it the conditions it needs.
///
/// | claim | conditions | what relies on it |
/// |---|---|---|
/// | `invariance` | decrease, positivity, roa | analyze, mission, the monitor (the level-set guarantees) |
/// | `closed_loop` | invariance + controller_bound, controller_decrease | the stored linear law driving the car |
/// | `{"conditions": [...]}` | exactly the listed ones | nothing beyond the listed conditions |
///
/// A certificate is certified for its claim only when every condition the claim needs is
/// present and proved; a claim with no condition certifies nothing.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Claim {
    Invariance,
    ClosedLoop,
    Conditions(Vec<ConditionKind>),
}

impl Claim {
    pub const INVARIANCE: [ConditionKind; 3] = [
        ConditionKind::Decrease,
        ConditionKind::Positivity,
        ConditionKind::Roa,
    ];

    /// The conditions the claim needs, in the canonical order, each once.
    pub fn required(&self) -> Vec<ConditionKind> {
        let mut v = match self {
            Claim::Invariance => Claim::INVARIANCE.to_vec(),
            Claim::ClosedLoop => ConditionKind::ALL.to_vec(),
            Claim::Conditions(list) => list.clone(),
        };
        v.sort();
        v.dedup();
        v
    }

    /// True when certifying `self` certifies `other` too (every condition `other` needs is
    /// one `self` needs).
    pub fn includes(&self, other: &Claim) -> bool {
        let mine = self.required();
        other.required().iter().all(|k| mine.contains(k))
    }

    /// `invariance`, `closed_loop`, or the list of conditions joined by `+`.
    pub fn name(&self) -> String {
        match self {
            Claim::Invariance => "invariance".into(),
            Claim::ClosedLoop => "closed_loop".into(),
            Claim::Conditions(list) => {
                let names: Vec<&str> = list.iter().map(|k| k.name()).collect();
                if names.is_empty() {
                    "(no condition)".into()
                } else {
                    names.join("+")
                }
            }
        }
    }

    /// Parses `invariance`, `closed_loop`, or a comma-separated list of condition names
    /// (which names exactly those conditions).
    pub fn parse(s: &str) -> Result<Claim, String> {
        match s.trim() {
            "invariance" => Ok(Claim::Invariance),
            "closed_loop" | "closed-loop" => Ok(Claim::ClosedLoop),
            other => {
                let list = ConditionKind::list(other)?;
                if list.is_empty() {
                    Err("a claim needs at least one condition".into())
                } else {
                    Ok(Claim::Conditions(list))
                }
            }
        }
    }
}

/// A list of conditions names exactly those (no named guarantee).
impl From<Vec<ConditionKind>> for Claim {
    fn from(list: Vec<ConditionKind>) -> Claim {
        Claim::Conditions(list)
    }
}

impl std::fmt::Display for Claim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ConditionKind::*;

    #[test]
    fn named_claims_need_their_conditions() {
        assert_eq!(
            Claim::Invariance.required(),
            vec![Decrease, Positivity, Roa]
        );
        assert_eq!(Claim::ClosedLoop.required().len(), 5);
        assert!(Claim::ClosedLoop.includes(&Claim::Invariance));
        assert!(!Claim::Invariance.includes(&Claim::ClosedLoop));
        assert!(!Claim::Conditions(vec![Positivity]).includes(&Claim::Invariance));
        assert!(Claim::Conditions(vec![Roa, Positivity, Decrease]).includes(&Claim::Invariance));
        assert_eq!(
            Claim::parse("decrease, roa"),
            Ok(Claim::Conditions(vec![Decrease, Roa]))
        );
        assert!(Claim::parse("").is_err());
        assert!(Claim::parse("decrease,bogus").is_err());
    }

    #[test]
    fn claims_have_a_stable_text() {
        let j = |c: &Claim| serde_json::to_string(c).unwrap();
        assert_eq!(j(&Claim::Invariance), "\"invariance\"");
        assert_eq!(j(&Claim::ClosedLoop), "\"closed_loop\"");
        assert_eq!(
            j(&Claim::Conditions(vec![Positivity])),
            "{\"conditions\":[\"positivity\"]}"
        );
        let back: Claim = serde_json::from_str("{\"conditions\":[\"decrease\"]}").unwrap();
        assert_eq!(back, Claim::Conditions(vec![Decrease]));
    }
}
