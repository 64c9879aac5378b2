//! The specification, `docs/math.md`, carried inside the report (its appendix), so that the
//! report's links into it work offline and a printed report holds what it refers to.
//! A small Markdown subset is rendered: headings, paragraphs, lists, fenced blocks and
//! tables (kept as preformatted text), `code` spans. Everything else is shown as written.

use crate::html::{esc, spec_anchor};

/// The text of `docs/math.md` when this tool was built.
pub const MATH: &str = include_str!("../../../docs/math.md");

/// `code` spans of an escaped line.
fn inline(line: &str) -> String {
    let mut out = String::new();
    for (i, part) in esc(line).split('`').enumerate() {
        if i % 2 == 1 {
            out += &format!("<code>{part}</code>");
        } else {
            out += part;
        }
    }
    out
}

/// The appendix: `docs/math.md` as HTML, its `##` headings carrying the anchors the report
/// links to ([`spec_anchor`]).
pub fn appendix() -> String {
    let mut out = String::from(
        "<section id=\"spec\" class=\"spec\"><h2>Appendix: the specification (docs/math.md)</h2>",
    );
    let mut para: Vec<&str> = Vec::new();
    let mut list = false;
    let mut pre: Option<Vec<&str>> = None;
    let mut rows: Vec<&str> = Vec::new();
    let flush = |para: &mut Vec<&str>, out: &mut String| {
        if !para.is_empty() {
            *out += &format!("<p>{}</p>", inline(&para.join(" ")));
            para.clear();
        }
    };
    for line in MATH.lines() {
        if let Some(block) = pre.as_mut() {
            if line.starts_with("```") {
                out += &format!("<pre>{}</pre>", esc(&block.join("\n")));
                pre = None;
            } else {
                block.push(line);
            }
            continue;
        }
        if line.starts_with('|') {
            flush(&mut para, &mut out);
            rows.push(line);
            continue;
        } else if !rows.is_empty() {
            out += &format!("<pre class=\"md-table\">{}</pre>", esc(&rows.join("\n")));
            rows.clear();
        }
        let is_item = line.starts_with("- ");
        let continues_item = list && line.starts_with("  ") && !line.trim().is_empty();
        if list && !is_item && !continues_item {
            flush(&mut para, &mut out);
            out += "</li></ul>";
            list = false;
        }
        if line.starts_with("```") {
            flush(&mut para, &mut out);
            pre = Some(Vec::new());
        } else if let Some(h) = line.strip_prefix("## ") {
            flush(&mut para, &mut out);
            out += &format!("<h3 id=\"{}\">{}</h3>", spec_anchor(h), esc(h));
        } else if let Some(h) = line.strip_prefix("# ") {
            flush(&mut para, &mut out);
            out += &format!("<h3>{}</h3>", esc(h));
        } else if is_item {
            flush(&mut para, &mut out);
            out += if list { "</li><li>" } else { "<ul><li>" };
            list = true;
            para.push(&line[2..]);
        } else if line.trim().is_empty() {
            flush(&mut para, &mut out);
        } else {
            para.push(line.trim());
        }
    }
    flush(&mut para, &mut out);
    if !rows.is_empty() {
        out += &format!("<pre class=\"md-table\">{}</pre>", esc(&rows.join("\n")));
    }
    if list {
        out += "</li></ul>";
    }
    out + "</section>"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_section_the_report_links_to_is_in_the_appendix() {
        let a = appendix();
        for h in [
            "Model",
            "The CLF conditions",
            "What a certificate claims",
            "Level sets",
            "Sampled control: what the runtime monitor proves",
            "Minimal required steering u_req",
            "Curvature limit",
        ] {
            assert!(a.contains(&format!("id=\"{}\"", spec_anchor(h))), "{h}");
        }
        assert!(!a.contains("```"));
    }
}
