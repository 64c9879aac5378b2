//! The figures that bound a set: the extents of S_c, and the heading reached on the path.

use super::{ABOVE_BETA_IN, Judge, Judged, fail, need, one, sound, unfit};
use crate::eval::pt;
use crate::figures::fig;
use clfcert_cert::{FigureCert, FigureClaim, Shape, Sound};

impl Judge<'_> {
    /// `{set}.{d,theta}.{max,min}`: V > c on D_out ∩ {x ≥ b} (resp. ≤ −b side), so S_c has
    /// x < b: `value[1]` ≥ b (resp. `value[0]` ≤ b). `set` is one of [`SETS`](super::SETS).
    pub(super) fn extent(&self, f: &FigureCert, set: &str) -> Judged {
        let Some((
            FigureClaim::Above {
                set: Shape::Disc { r },
                level,
            },
            b,
        )) = one(f)
        else {
            return unfit();
        };
        if *r != self.r_out {
            return unfit();
        }
        let mut parts = f.name.split('.').skip(1);
        let (coord, side) = (parts.next(), parts.next());
        let (lo, hi) = if coord == Some("d") {
            (b.d, b.t)
        } else {
            (b.t, b.d)
        };
        let r_out = self.r_out;
        let others = hi.lo <= -r_out && hi.hi >= r_out;
        let bounds = match side {
            Some("max") => lo.hi >= r_out && f.value[1] >= lo.lo && f.sound == Sound::Upper,
            Some("min") => lo.lo <= -r_out && f.value[0] <= lo.hi && f.sound == Sound::Lower,
            _ => false,
        };
        need(
            others && bounds,
            "the proof's region does not bound the stated extent",
        )?;
        self.set_level(set, *level)
    }

    /// Whether `level`, one extent's, is the level of the set `name`.
    fn set_level(&self, name: &str, level: f64) -> Judged {
        let range = self.set_range(name);
        need(
            self.below_star(level)
                && (!ABOVE_BETA_IN.contains(&name) || self.beta_in.is_some_and(|b| level >= b)),
            "the set's level is not between beta_in and beta*",
        )?;
        need(
            range.is_some_and(|(lo, hi)| lo == hi),
            "the set's extents are proved at different levels",
        )?;
        match name {
            "roa" => need(
                self.roa_level() == Some(level),
                "the region of attraction's level is not the number just below beta*",
            ),
            "steady_sampled" => match &self.sampled {
                Ok(floor) => need(
                    level >= *floor,
                    "the set is below beta_in + epsilon of the certificate's sampling",
                ),
                Err(why) => Err(why.clone()),
            },
            "start" => match fig(self.figs, "start.level") {
                Some(s) => need(
                    level >= s.value[1],
                    "the set is below the start state's proved level",
                ),
                None => fail("the figure start.level that states V at the start state is missing"),
            },
            "ultimate" => match fig(self.figs, "ultimate.level") {
                Some(u) => need(
                    level >= u.value[1],
                    "the set is below the ultimate bound's level",
                ),
                None => fail("the figure ultimate.level that states the set's level is missing"),
            },
            _ => Ok(()),
        }
    }

    /// `start.level`: V < c on the point box {x0}, a point of D_out, so the start state's
    /// set is S_c (or S_{β_in} when larger).
    pub(super) fn start_level(&self, f: &FigureCert) -> Judged {
        let Some((
            FigureClaim::Below {
                set: Shape::Disc { r },
                level,
            },
            b,
        )) = one(f)
        else {
            return unfit();
        };
        let sq = |x: f64| pt(x) * pt(x);
        let in_disc = (sq(b.d.lo) + sq(b.t.lo)).sup() <= sq(self.r_out).inf();
        need(
            *r == self.r_out
                && b.d.lo == b.d.hi
                && b.t.lo == b.t.hi
                && in_disc
                && f.value[1] >= *level,
            "the proof is not V < c at a start state of the region",
        )?;
        sound(f, Sound::Upper)
    }

    /// `on_path.theta.{max,min}`: V < β* on the segment {0} × [0, θ] (resp. [θ, 0]).
    pub(super) fn on_path(&self, f: &FigureCert) -> Judged {
        let Some((
            FigureClaim::Below {
                set: Shape::Disc { r },
                level,
            },
            b,
        )) = one(f)
        else {
            return unfit();
        };
        // On the path and inside D_out, so that the figure's end is a state of D_out. (A
        // segment reaching past r_out cannot be proved anyway: it holds the circle's point
        // (0, ±r_out), where V > β*; a review of 2026-12-25 asked for the bound stated.)
        let seg = b.d.lo == 0.0 && b.d.hi == 0.0 && -self.r_out <= b.t.lo && b.t.hi <= self.r_out;
        let ok = if f.name.ends_with("max") {
            b.t.lo <= 0.0 && f.value[0] <= b.t.hi && f.sound == Sound::Lower
        } else {
            b.t.hi >= 0.0 && f.value[1] >= b.t.lo && f.sound == Sound::Upper
        };
        need(
            *r == self.r_out && seg && ok && self.beta_star.is_some_and(|bs| *level <= bs),
            "the proof is not V < beta* on the stated segment of the path",
        )
    }
}
