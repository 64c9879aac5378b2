//! The SVG of a mission (`mission --plot`): the funnel map (path, funnel edges, track
//! corridor, obstacles, start pose, every offending section) above the path's curvature
//! κ(s) against the limit. Drawn by the report crate, from the same view as the reviewer's
//! report (one drawing of a mission), here from the mission check so that a rejected
//! mission is drawn too.

use super::Report;
use crate::certificate::write_atomic;
use crate::error::Error;
use clfcert_cert::Params;
use clfcert_input::path::Path;
use clfcert_report::track::{MissionView, Spot, car_length, standalone};
use std::path::Path as FsPath;

/// The view of a mission check's report, for a car with these parameters.
pub fn view(r: &Report, p: &Params) -> MissionView {
    MissionView {
        funnel: r.funnel.as_ref().map(|f| (f.left, f.right)),
        start: r.start_pose,
        car_length: car_length(p),
        curvature: r.curvature.path,
        limit: r
            .curvature
            .limit
            .as_ref()
            .map(|l| (l.kind.clone(), l.value)),
        offences: r
            .offences
            .iter()
            .map(|o| Spot {
                s: o.s,
                at: o.at,
                what: format!("{}: {}", o.check, o.what),
            })
            .collect(),
    }
}

pub fn write(file: &FsPath, path: &Path, r: &Report, p: &Params) -> Result<(), Error> {
    let title = format!("Mission {}: {:?}", r.path, r.verdict).to_lowercase();
    write_atomic(file, standalone(path, &view(r, p), &title).as_bytes())
}
