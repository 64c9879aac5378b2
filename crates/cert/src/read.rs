//! A one-pass reader for [`Proof`], whose wire form is internally tagged (`"kind"`).
//!
//! serde's derived reader of an internally tagged enum cannot know the variant before it has
//! seen the tag, which may come last, so it first copies the whole object into a generic
//! tree and then reads the variant from that tree: every leaf of every cover was parsed
//! twice, and the copy was a tenth of an audit's work. [`ProofFields`] holds every variant's
//! fields; the object is read once, in any order, and [`Proof::try_from`] then checks them
//! against the kind. What is accepted is what the derived reader accepted: a missing field,
//! a field of another kind, an unknown field, a `null` for a value and an unknown kind are
//! errors (`tests`).

use crate::certificate::{Cover, Proof};
use serde::{Deserialize, Deserializer};

/// The variants' names, as written.
#[derive(Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Kind {
    Cover,
    Levels,
    Bound,
    None,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Cover => "cover",
            Kind::Levels => "levels",
            Kind::Bound => "bound",
            Kind::None => "none",
        }
    }
}

/// A present field's value: `null` is read as `T` (and so refused), absence is `None`.
fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

/// Every field a proof of some kind has, as read.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ProofFields {
    kind: Kind,
    #[serde(default, deserialize_with = "present")]
    cover: Option<Cover>,
    #[serde(default, deserialize_with = "present")]
    tau: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    outer_angle: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    disc: Option<Cover>,
    #[serde(default, deserialize_with = "present")]
    circle: Option<Cover>,
    #[serde(default, deserialize_with = "present")]
    upper: Option<f64>,
}

/// The field `name`, which a proof of this kind needs.
fn need<T>(v: &mut Option<T>, name: &str) -> Result<T, String> {
    v.take().ok_or_else(|| format!("missing field `{name}`"))
}

impl TryFrom<ProofFields> for Proof {
    type Error = String;

    fn try_from(mut f: ProofFields) -> Result<Proof, String> {
        let proof = match f.kind {
            Kind::Cover => Proof::Cover {
                cover: need(&mut f.cover, "cover")?,
            },
            Kind::Levels => Proof::Levels {
                tau: need(&mut f.tau, "tau")?,
                outer_angle: need(&mut f.outer_angle, "outer_angle")?,
                disc: need(&mut f.disc, "disc")?,
                circle: need(&mut f.circle, "circle")?,
            },
            Kind::Bound => Proof::Bound {
                upper: need(&mut f.upper, "upper")?,
            },
            Kind::None => Proof::None,
        };
        let left = [
            ("cover", f.cover.is_some()),
            ("tau", f.tau.is_some()),
            ("outer_angle", f.outer_angle.is_some()),
            ("disc", f.disc.is_some()),
            ("circle", f.circle.is_some()),
            ("upper", f.upper.is_some()),
        ];
        match left.iter().find(|(_, is)| *is) {
            Some((name, _)) => Err(format!(
                "unknown field `{name}` in a proof of kind `{}`",
                f.kind.name()
            )),
            None => Ok(proof),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::certificate::Proof;

    fn read(s: &str) -> Result<Proof, String> {
        serde_json::from_str(s).map_err(|e| e.to_string())
    }

    const COVER: &str = r#"{"root": [0, 1, 0, 1], "splits": ".", "leaves": [{"b": [0, 1, 0, 1], "by": "outside"}]}"#;

    /// Every kind reads back what the writer wrote, in any field order.
    #[test]
    fn round_trip_of_every_kind() {
        let cover: crate::certificate::Cover = serde_json::from_str(COVER).unwrap();
        for p in [
            Proof::Cover {
                cover: cover.clone(),
            },
            Proof::Levels {
                tau: 0.25,
                outer_angle: -1.5,
                disc: cover.clone(),
                circle: cover,
            },
            Proof::Bound { upper: 0.4 },
            Proof::None,
        ] {
            let s = serde_json::to_string(&p).unwrap();
            assert_eq!(read(&s).unwrap(), p, "{s}");
        }
        let late = format!(r#"{{"cover": {COVER}, "kind": "cover"}}"#);
        assert!(matches!(read(&late), Ok(Proof::Cover { .. })));
    }

    /// What the derived reader refused is refused, with the field named.
    #[test]
    fn refuses_what_the_derived_reader_refused() {
        let cases = [
            (r#"{"kind": "bound"}"#.to_string(), "missing field `upper`"),
            (r#"{"upper": 1}"#.to_string(), "missing field `kind`"),
            (r#"{"kind": "cube"}"#.to_string(), "unknown variant `cube`"),
            (
                r#"{"kind": "bound", "upper": null}"#.to_string(),
                "invalid type: null",
            ),
            (
                r#"{"kind": "bound", "upper": 1, "tau": 2}"#.to_string(),
                "unknown field `tau` in a proof of kind `bound`",
            ),
            (
                format!(r#"{{"kind": "none", "cover": {COVER}}}"#),
                "unknown field `cover` in a proof of kind `none`",
            ),
            (
                r#"{"kind": "none", "extra": 1}"#.to_string(),
                "unknown field `extra`",
            ),
            (
                format!(r#"{{"kind": "levels", "tau": 1, "outer_angle": 0, "disc": {COVER}}}"#),
                "missing field `circle`",
            ),
            (
                r#"{"kind": "bound", "upper": 1, "upper": 2}"#.to_string(),
                "duplicate field `upper`",
            ),
        ];
        for (s, want) in cases {
            let e = read(&s).expect_err(&s);
            assert!(e.contains(want), "{s}: {e}");
        }
    }
}
