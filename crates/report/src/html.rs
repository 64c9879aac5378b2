//! Small HTML helpers: escaping, numbers, tables. Everything the report writes goes through
//! [`esc`], so no input file can inject markup into it.

/// `s` with the five HTML-special characters escaped.
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A number as a reviewer reads it: 6 significant digits, rounded to nearest (for values
/// that bound nothing; enclosures use [`ival`]). ASCII minus, so a value can be pasted into
/// a command line.
pub fn num(x: f64) -> String {
    rounded(x, None)
}

/// An enclosure `[lo, hi]` at 6 significant digits, rounded outward: the printed interval
/// contains the certified one, so a printed bound is never tighter than the proved one.
pub fn ival(v: [f64; 2]) -> String {
    format!(
        "[{}, {}]",
        rounded(v[0], Some(false)),
        rounded(v[1], Some(true))
    )
}

/// `x` at 6 significant digits; `up`: `Some(true)` never below x, `Some(false)` never above.
pub fn rounded(x: f64, up: Option<bool>) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "∞".into() } else { "-∞".into() };
    }
    let sci = x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e6);
    let digits = (5 - x.abs().log10().floor() as i32).clamp(0, 9) as usize;
    let show = |y: f64| {
        if sci {
            format!("{y:.5e}")
        } else {
            format!("{y:.digits$}")
        }
    };
    let mut s = show(x);
    if let Some(up) = up {
        // One unit in the last printed place, then re-printed until on the right side.
        let unit = if sci {
            10f64.powi(x.abs().log10().floor() as i32 - 5)
        } else {
            10f64.powi(-(digits as i32))
        };
        let mut y = x;
        for _ in 0..4 {
            let p: f64 = s.parse().unwrap_or(x);
            if (up && p >= x) || (!up && p <= x) {
                break;
            }
            y = if up { y + unit } else { y - unit };
            s = show(y);
        }
    }
    if let Some(up) = up {
        // Should the steps above not have reached the right side, the exact shortest
        // representation (round-trips to x) is never on the wrong one.
        let p: f64 = s.parse().unwrap_or(f64::NAN);
        if !((up && p >= x) || (!up && p <= x)) {
            s = format!("{x:?}");
        }
    }
    if !sci && s.contains('.') {
        s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    if s == "-0" { "0".into() } else { s }
}

/// A table: header cells and rows of cells that are already HTML.
pub fn table(class: &str, head: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!("<table class=\"{class}\"><thead><tr>");
    for h in head {
        s += &format!("<th>{}</th>", esc(h));
    }
    s += "</tr></thead><tbody>";
    for r in rows {
        s += "<tr>";
        for c in r {
            s += &format!("<td>{c}</td>");
        }
        s += "</tr>";
    }
    s + "</tbody></table>"
}

/// A two-column table of names and values (both already HTML).
pub fn facts(rows: &[(&str, String)]) -> String {
    let mut s = String::from("<table class=\"facts\"><tbody>");
    for (k, v) in rows {
        s += &format!("<tr><th scope=\"row\">{}</th><td>{v}</td></tr>", esc(k));
    }
    s + "</tbody></table>"
}

/// The anchor of a `docs/math.md` section heading inside the report (its appendix).
pub fn spec_anchor(heading: &str) -> String {
    let mut slug = String::from("math-");
    for c in heading.chars().flat_map(char::to_lowercase) {
        if c.is_ascii_alphanumeric() || c == '_' {
            slug.push(c);
        } else if (c == ' ' || c == '-') && !slug.ends_with('-') {
            slug.push('-');
        }
    }
    slug.trim_end_matches('-').to_string()
}

/// A link to a `docs/math.md` section (kept in the report's appendix).
pub fn spec_link(heading: &str) -> String {
    format!(
        "<a href=\"#{}\">docs/math.md § {}</a>",
        spec_anchor(heading),
        esc(heading)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markup_in_input_is_escaped() {
        assert_eq!(
            esc("<a href='x'>&\"</a>"),
            "&lt;a href=&#39;x&#39;&gt;&amp;&quot;&lt;/a&gt;"
        );
    }

    #[test]
    fn numbers_read_well() {
        assert_eq!(num(0.5423583147466617), "0.542358");
        assert_eq!(num(-0.37598652382330977), "-0.375987");
        assert_eq!(num(2.0), "2");
        assert_eq!(num(1234.5678), "1234.57");
        assert_eq!(num(2.5e-10), "2.50000e-10");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(f64::INFINITY), "∞");
    }

    #[test]
    fn enclosures_are_printed_outward() {
        // 0.5423583147 would print as 0.542358 (below: fine for lo) and 0.5427349 as
        // 0.542735 (above: fine for hi); the other ends must move outward.
        assert_eq!(
            ival([0.5423583147466617, 0.5427349091954782]),
            "[0.542358, 0.542735]"
        );
        assert_eq!(ival([0.5423589, 0.5427341]), "[0.542358, 0.542735]");
        assert_eq!(
            ival([-0.37598652382330977, -0.37053432284378757]),
            "[-0.375987, -0.370534]"
        );
        assert_eq!(ival([1.0, 2.0]), "[1, 2]");
        assert_eq!(ival([2.5000001e-10, 2.5e-10]), "[2.50000e-10, 2.50000e-10]");
        for x in [0.1, 0.123456789, -7.77777777, 3.0e-7, 123456.789, 2.0e7] {
            let lo: f64 = rounded(x, Some(false)).parse().unwrap();
            let hi: f64 = rounded(x, Some(true)).parse().unwrap();
            assert!(lo <= x && x <= hi, "{x}: {lo} {hi}");
        }
    }

    #[test]
    fn anchors_follow_the_headings() {
        assert_eq!(spec_anchor("Level sets"), "math-level-sets");
        assert_eq!(
            spec_anchor("Minimal required steering u_req"),
            "math-minimal-required-steering-u_req"
        );
        assert_eq!(
            spec_anchor("Sampled control: what the runtime monitor proves"),
            "math-sampled-control-what-the-runtime-monitor-proves"
        );
    }
}
