//! Building certificates from proofs (the format itself is `clfcert-cert`) and writing
//! output files so that nothing is ever written half-way.

use crate::bnb::Search;
use crate::certify::{Evidence, Outcome};
use crate::conditions::Setup;
use crate::error::Error;
use clfcert_cert::{
    Certificate, ConditionCert, Cover, FORMAT, FORMAT_VERSION, Leaf, ModelBinding, Proof,
};
use clfcert_input::model::Model;
use std::path::Path;

/// The cover a search built: its root, its split string and its leaves in pre-order.
pub fn cover_of(s: &Search) -> Cover {
    let leaves = s
        .tree
        .leaves()
        .into_iter()
        .map(|l| Leaf {
            b: l.b,
            by: l.by,
            bound: l.by.closes().then_some(l.bound),
            smt: s.tree.smt.get(&l.node).cloned().unwrap_or_default(),
        })
        .collect();
    Cover {
        root: s.tree.boxes[0],
        splits: s.tree.splits(),
        leaves,
    }
}

fn proof_of(e: &Evidence) -> Proof {
    match e {
        Evidence::Cover(s) => Proof::Cover { cover: cover_of(s) },
        Evidence::Levels {
            tau,
            outer_angle,
            disc,
            circle,
        } => Proof::Levels {
            tau: *tau,
            outer_angle: *outer_angle,
            disc: cover_of(disc),
            circle: cover_of(circle),
        },
        Evidence::Bound { upper } => Proof::Bound { upper: *upper },
        Evidence::None => Proof::None,
    }
}

/// The certificate of `outcome`: the proof of every condition of its claim for `model`
/// under `setup`'s parameters and controller.
pub fn build(model: &Model, setup: &Setup, outcome: &Outcome) -> Certificate {
    let conditions = outcome
        .conditions
        .iter()
        .map(|c| ConditionCert {
            name: c.kind,
            verdict: c.verdict,
            margin: c.margin,
            witness: c.witness,
            counterexample: c.counterexample.clone(),
            proof: proof_of(&c.evidence),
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
        claim: outcome.claim.clone(),
        verdict: outcome.verdict,
        v0: outcome.v0,
        conditions,
        shard: outcome.shard,
        figures: vec![],
        sampling: None,
        mission: None,
    }
}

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
