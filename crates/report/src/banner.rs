//! The verdict banner: what the independent checker's audit lets the report say. The banner
//! says CERTIFIED only when the audit found the certificate valid, whole and certified for
//! its claim; everything else says what failed or what was not re-checked.

use crate::html::{ival, num};
use clfcert_cert::{Certificate, Claim, Verdict};
use clfcert_check::AuditReport;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tone {
    Ok,
    Bad,
    Warn,
}

impl Tone {
    pub fn class(self) -> &'static str {
        match self {
            Tone::Ok => "ok",
            Tone::Bad => "bad",
            Tone::Warn => "warn",
        }
    }
}

/// The banner: its tone, its first line and the lines under it (plain text).
pub struct Banner {
    pub tone: Tone,
    pub title: String,
    pub lines: Vec<String>,
}

/// What the claim guarantees, in words.
pub fn guarantee(cert: &Certificate) -> String {
    if let Some(m) = &cert.mission {
        return format!(
            "mission: on the path {}, from the recorded start, the state stays in the funnel S_c_m (c_m = {}) for the whole path, within {} m left and {} m right of it",
            m.path_file,
            num(m.c_m),
            num(m.left),
            num(m.right)
        );
    }
    match &cert.claim {
        Claim::Invariance => "invariance: V decreases under some admissible steering everywhere on the Lyapunov region A, so every sublevel set S_c with β_in ≤ c < β* is invariant and the maximal one is a region of attraction".into(),
        Claim::ClosedLoop => "closed loop: the stored linear law u = k·x stays within the steering limit and makes V decrease everywhere on the Lyapunov region A, so under it every sublevel set S_c with β_in ≤ c < β* is invariant (and so under any input that makes V decrease)".into(),
        Claim::Conditions(_) => format!("only the listed conditions ({}); no named guarantee follows", cert.claim.name()),
    }
}

pub fn banner(cert: &Certificate, audit: &AuditReport) -> Banner {
    let problems: Vec<String> = audit.all_problems().map(|p| p.to_string()).collect();
    if !problems.is_empty() {
        let mut lines: Vec<String> = problems.iter().take(20).cloned().collect();
        if problems.len() > 20 {
            lines.push(format!("… and {} more problems", problems.len() - 20));
        }
        return Banner {
            tone: Tone::Bad,
            title: format!(
                "INVALID: the certificate does not re-verify ({} problem{})",
                problems.len(),
                if problems.len() == 1 { "" } else { "s" }
            ),
            lines,
        };
    }
    if !audit.valid {
        let mut lines = Vec::new();
        if audit.smt_unchecked > 0 {
            lines.push(format!(
                "{} leaves closed by z3 were not re-run",
                audit.smt_unchecked
            ));
        }
        if audit.out_of_time {
            lines.push(format!(
                "the time budget (--timeout) ran out: {} leaves were not re-checked",
                audit.leaves_out_of_time
            ));
        }
        if audit.mission_unchecked {
            lines.push(
                "the mission section was not re-checked: the report needs the path file (--path)"
                    .into(),
            );
        }
        return Banner {
            tone: Tone::Warn,
            title: "NOT RE-CHECKED: nothing failed, but not every claim was re-verified".into(),
            lines,
        };
    }
    if audit.partial {
        let part = cert
            .shard
            .map_or(String::new(), |s| format!(" ({} of {})", s.index, s.count));
        return Banner {
            tone: Tone::Warn,
            title: format!("PARTIAL: one shard{part} of a split proof; it certifies nothing alone"),
            lines: vec![
                "join the shards with `clfcert merge` and report on the merged certificate".into(),
            ],
        };
    }
    match audit.verdict {
        Verdict::Certified if audit.claim_holds => Banner {
            tone: Tone::Ok,
            title: format!("CERTIFIED: {}", if cert.mission.is_some() { "mission".to_string() } else { cert.claim.name() }),
            lines: vec![guarantee(cert), "re-verified by the independent checker (no search, no prover code)".into()],
        },
        Verdict::Refuted => {
            let mut lines: Vec<String> = cert
                .conditions
                .iter()
                .filter_map(|c| {
                    let x = c.counterexample.as_ref()?;
                    let at = if x.at.is_empty() { String::new() } else { format!(" at {}", x.at) };
                    Some(format!(
                        "{} fails at (d_e, θ_e) = ({}, {}){at}: the quantity lies in {}, and {}",
                        c.name.name(),
                        x.state[0],
                        x.state[1],
                        ival(x.value),
                        c.name.margin_meaning()
                    ))
                })
                .collect();
            lines.push("each counterexample was re-evaluated by the independent checker".into());
            let failed: Vec<&str> = cert.conditions.iter().filter(|c| c.verdict == Verdict::Refuted).map(|c| c.name.name()).collect();
            Banner { tone: Tone::Bad, title: format!("REFUTED: {} fails", failed.join(", ")), lines }
        }
        Verdict::Certified => Banner {
            tone: Tone::Warn,
            title: "NOT CERTIFIED: the conditions listed are proved, but not every condition the claim needs".into(),
            lines: vec![format!("the claim {} needs {}", cert.claim.name(), cert.claim.required().iter().map(|k| k.name()).collect::<Vec<_>>().join(", "))],
        },
        Verdict::Inconclusive => {
            let open: Vec<String> = cert
                .conditions
                .iter()
                .filter(|c| c.verdict != Verdict::Certified)
                .map(|c| format!("{}: {}", c.name.name(), c.verdict))
                .collect();
            Banner { tone: Tone::Warn, title: "INCONCLUSIVE: neither proved nor refuted".into(), lines: open }
        }
    }
}
