//! The one-page report as a tiny document model rendered to Markdown and to
//! self-contained HTML (figures embedded as inline SVG).

use super::util::html_escape;

/// A block of the report.
#[derive(Clone, Debug)]
pub(crate) enum Block {
    /// Top-level title.
    Title(String),
    /// Section heading.
    Section(String),
    /// Paragraph; `code` spans in backticks.
    Para(String),
    /// Bullet list.
    List(Vec<String>),
    /// Table with a header row.
    Table {
        header: Vec<String>,
        rows: Vec<Vec<String>>,
    },
    /// A figure: heading, image, paragraph and notes.
    Figure(DocFigure),
}

/// One figure of the report.
#[derive(Clone, Debug)]
pub(crate) struct DocFigure {
    pub heading: String,
    /// Basename under `figures/`.
    pub name: String,
    pub alt: String,
    pub paragraph: String,
    pub notes: Vec<String>,
    /// The SVG document, embedded in the HTML.
    pub svg: String,
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// Render as GitHub-flavoured Markdown.
pub(crate) fn markdown(blocks: &[Block]) -> String {
    let mut o = String::new();
    for b in blocks {
        match b {
            Block::Title(t) => o.push_str(&format!("# {t}\n\n")),
            Block::Section(t) => o.push_str(&format!("## {t}\n\n")),
            Block::Para(t) => o.push_str(&format!("{t}\n\n")),
            Block::List(items) => {
                for i in items {
                    o.push_str(&format!("- {i}\n"));
                }
                o.push('\n');
            }
            Block::Table { header, rows } => {
                let cells = |r: &[String]| {
                    format!(
                        "| {} |\n",
                        r.iter().map(|c| md_cell(c)).collect::<Vec<_>>().join(" | ")
                    )
                };
                o.push_str(&cells(header));
                o.push_str(&format!(
                    "|{}\n",
                    header.iter().map(|_| "---|").collect::<String>()
                ));
                for r in rows {
                    o.push_str(&cells(r));
                }
                o.push('\n');
            }
            Block::Figure(f) => {
                o.push_str(&format!("### {}\n\n", f.heading));
                o.push_str(&format!("![{}](figures/{}.svg)\n\n", f.alt, f.name));
                o.push_str(&format!(
                    "Files: [`figures/{0}.png`](figures/{0}.png), [`figures/{0}.svg`](figures/{0}.svg).\n\n",
                    f.name
                ));
                o.push_str(&format!("{}\n\n", f.paragraph));
                for n in &f.notes {
                    o.push_str(&format!("- Note: {n}\n"));
                }
                if !f.notes.is_empty() {
                    o.push('\n');
                }
            }
        }
    }
    while o.ends_with("\n\n") {
        o.pop();
    }
    o
}

/// Escape text and turn `code` spans into <code> elements.
fn inline(s: &str) -> String {
    let mut o = String::new();
    for (i, part) in s.split('`').enumerate() {
        if i % 2 == 1 {
            o.push_str("<code>");
            o.push_str(&html_escape(part));
            o.push_str("</code>");
        } else {
            o.push_str(&html_escape(part));
        }
    }
    o
}

const STYLE: &str = "body{font-family:'DejaVu Sans',Verdana,sans-serif;max-width:1320px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
table{border-collapse:collapse;margin:0.5em 0 1.2em;font-size:0.9em}\
th,td{border:1px solid #bbb;padding:0.25em 0.55em;text-align:right}\
th{background:#eee}td:first-child,th:first-child{text-align:left}\
figure{margin:1em 0 2em}figure svg{max-width:100%;height:auto;border:1px solid #ddd}\
code{background:#f4f4f4;padding:0 0.2em}.note{color:#555}.wide{overflow-x:auto}";

/// Remove an XML declaration or doctype before the `<svg` root so the SVG
/// can be inlined in HTML.
fn svg_body(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

/// Render as one self-contained HTML page.
pub(crate) fn html(blocks: &[Block], title: &str) -> String {
    let mut o = String::new();
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    o.push_str(&format!("<title>{}</title>\n", html_escape(title)));
    o.push_str(&format!("<style>{STYLE}</style>\n</head>\n<body>\n"));
    for b in blocks {
        match b {
            Block::Title(t) => o.push_str(&format!("<h1>{}</h1>\n", inline(t))),
            Block::Section(t) => o.push_str(&format!("<h2>{}</h2>\n", inline(t))),
            Block::Para(t) => o.push_str(&format!("<p>{}</p>\n", inline(t))),
            Block::List(items) => {
                o.push_str("<ul>\n");
                for i in items {
                    o.push_str(&format!("<li>{}</li>\n", inline(i)));
                }
                o.push_str("</ul>\n");
            }
            Block::Table { header, rows } => {
                o.push_str("<div class=\"wide\"><table>\n<tr>");
                for h in header {
                    o.push_str(&format!("<th>{}</th>", inline(h)));
                }
                o.push_str("</tr>\n");
                for r in rows {
                    o.push_str("<tr>");
                    for c in r {
                        o.push_str(&format!("<td>{}</td>", inline(c)));
                    }
                    o.push_str("</tr>\n");
                }
                o.push_str("</table></div>\n");
            }
            Block::Figure(f) => {
                o.push_str(&format!(
                    "<figure id=\"{}\">\n<h3>{}</h3>\n",
                    html_escape(&f.name),
                    inline(&f.heading)
                ));
                o.push_str(svg_body(&f.svg));
                if !o.ends_with('\n') {
                    o.push('\n');
                }
                o.push_str(&format!(
                    "<figcaption><p>{}</p>\n<p class=\"note\">Files: <a href=\"figures/{n}.png\">figures/{n}.png</a>, <a href=\"figures/{n}.svg\">figures/{n}.svg</a></p>\n",
                    inline(&f.paragraph),
                    n = html_escape(&f.name)
                ));
                if !f.notes.is_empty() {
                    o.push_str("<ul class=\"note\">\n");
                    for n in &f.notes {
                        o.push_str(&format!("<li>Note: {}</li>\n", inline(n)));
                    }
                    o.push_str("</ul>\n");
                }
                o.push_str("</figcaption>\n</figure>\n");
            }
        }
    }
    o.push_str("</body>\n</html>\n");
    o
}
