//! The report as HTML (one self-contained file) and as Markdown (with the SVGs
//! beside it).

use std::fmt::Write as _;

use super::{Report, Table};

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn html_table(t: &Table) -> String {
    let mut s = String::from("<table><thead><tr>");
    for h in &t.header {
        let _ = write!(s, "<th>{}</th>", esc(h));
    }
    s.push_str("</tr></thead><tbody>");
    for r in &t.rows {
        s.push_str("<tr>");
        for c in r {
            let _ = write!(s, "<td>{}</td>", esc(c));
        }
        s.push_str("</tr>");
    }
    s.push_str("</tbody></table>");
    s
}

/// The report as one HTML page with its SVG plots inline.
pub fn to_html(r: &Report) -> String {
    let mut s = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>body{{font-family:sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;color:#222}}table{{border-collapse:collapse;margin:1em 0;font-size:13px}}th,td{{border:1px solid #bbb;padding:3px 8px;text-align:left}}th{{background:#eee}}figure{{margin:1em 0}}</style></head><body>\n<h1>{}</h1>\n",
        esc(&r.title),
        esc(&r.title)
    );
    for sec in &r.sections {
        let _ = writeln!(s, "<h2>{}</h2>", esc(&sec.heading));
        for p in &sec.text {
            let _ = writeln!(s, "<p>{}</p>", esc(p));
        }
        for (name, svg) in &sec.plots {
            let _ = writeln!(s, "<figure id=\"{name}\">{svg}</figure>");
        }
        for t in &sec.tables {
            s.push_str(&html_table(t));
            s.push('\n');
        }
    }
    s.push_str("</body></html>\n");
    s
}

/// The report as Markdown; plots are referenced as `plots/<name>.svg` and
/// returned to be written beside it.
pub fn to_markdown(r: &Report) -> (String, Vec<(String, String)>) {
    let mut s = format!("# {}\n\n", r.title);
    let mut files = Vec::new();
    for sec in &r.sections {
        let _ = writeln!(s, "## {}\n", sec.heading);
        for p in &sec.text {
            let _ = writeln!(s, "{p}\n");
        }
        for (name, svg) in &sec.plots {
            let _ = writeln!(s, "![{name}](plots/{name}.svg)\n");
            files.push((format!("{name}.svg"), svg.clone()));
        }
        for t in &sec.tables {
            let cell = |c: &String| c.replace('|', "\\|");
            let _ = writeln!(s, "| {} |", t.header.iter().map(cell).collect::<Vec<_>>().join(" | "));
            let _ = writeln!(s, "|{}|", t.header.iter().map(|_| "---").collect::<Vec<_>>().join("|"));
            for row in &t.rows {
                let _ = writeln!(s, "| {} |", row.iter().map(cell).collect::<Vec<_>>().join(" | "));
            }
            s.push('\n');
        }
    }
    (s, files)
}
