//! Verdicts and exit codes: a fixed convention other tools and CI depend on.
//!
//! | exit | meaning |
//! |---|---|
//! | 0 | certified (audit: the certificate is valid) |
//! | 1 | refuted, with a rigorously re-checked counterexample (audit: invalid) |
//! | 2 | inconclusive (budget exhausted, or not decidable as posed) |
//! | 64 | usage error (bad flags) |
//! | 65 | bad input data (model, vehicle, certificate or path file) |
//! | 70 | internal error (a bug, or an output that could not be written) |

use serde::{Deserialize, Serialize};

/// The verdict of one condition or of a whole run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Every part of the set is closed by a proof.
    Certified,
    /// Not decided: some part is open. Never a guess.
    Inconclusive,
    /// A counterexample is proved.
    Refuted,
}

impl Verdict {
    /// The worst of several verdicts: refuted > inconclusive > certified. Certified when
    /// there are none.
    pub fn worst(vs: impl IntoIterator<Item = Verdict>) -> Verdict {
        vs.into_iter().max().unwrap_or(Verdict::Certified)
    }

    pub fn exit_code(self) -> i32 {
        match self {
            Verdict::Certified => exit::OK,
            Verdict::Refuted => exit::REFUTED,
            Verdict::Inconclusive => exit::INCONCLUSIVE,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Certified => "certified",
            Verdict::Refuted => "refuted",
            Verdict::Inconclusive => "inconclusive",
        }
    }
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The exit codes (sysexits.h for the error codes).
pub mod exit {
    pub const OK: i32 = 0;
    pub const REFUTED: i32 = 1;
    pub const INCONCLUSIVE: i32 = 2;
    pub const USAGE: i32 = 64;
    pub const DATA: i32 = 65;
    pub const INTERNAL: i32 = 70;
    /// An output file (certificate, report, plot, log) cannot be created or written.
    pub const CANTCREAT: i32 = 73;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worst_orders_refuted_over_inconclusive_over_certified() {
        use Verdict::*;
        assert_eq!(Verdict::worst([Certified, Inconclusive]), Inconclusive);
        assert_eq!(Verdict::worst([Inconclusive, Refuted, Certified]), Refuted);
        assert_eq!(Verdict::worst([]), Certified);
        assert_eq!(
            (
                Certified.exit_code(),
                Refuted.exit_code(),
                Inconclusive.exit_code()
            ),
            (0, 1, 2)
        );
    }
}
