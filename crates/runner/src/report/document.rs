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
th,td{border:1px solid #bbb;padding:0.25em 0.55em;text-align:right;white-space:nowrap}\
td.long{white-space:normal;text-align:left}\
th{background:#eee}td:first-child,th:first-child{text-align:left}\
figure{margin:1em 0 2em}figure svg{max-width:100%;height:auto;border:1px solid #ddd}\
code{background:#f4f4f4;padding:0 0.2em;overflow-wrap:anywhere}.note{color:#555}\
.wide{overflow-x:auto;max-width:100%}\
.scroll{overflow-x:scroll;border-right:3px solid #bbb}\
.scroll td:first-child,.scroll th:first-child{position:sticky;left:0;background:#fff}.scroll th:first-child{background:#eee}";

/// Cells longer than this may wrap (a run table's noise or level list);
/// shorter ones, numbers and intervals among them, never do.
const WRAP_FROM: usize = 60;

/// The width of a table in the page, estimated from its text (px at
/// 0.9 em of 16 px DejaVu Sans, cell padding and borders included).
fn table_width(header: &[String], rows: &[Vec<String>]) -> usize {
    (0..header.len())
        .map(|j| {
            let chars = std::iter::once(header.get(j))
                .chain(rows.iter().map(|r| r.get(j)))
                .flatten()
                .map(|c| c.chars().count().min(WRAP_FROM))
                .max()
                .unwrap_or(0);
            chars * 9 + 18
        })
        .sum()
}

/// Tables wider than this (the page's text width) scroll sideways with
/// their first column held in place, under a note that says so.
const PAGE_WIDTH: usize = 1290;

/// Remove an XML declaration or doctype before the `<svg` root so the SVG
/// can be inlined in HTML.
fn svg_body(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

/// One table: cells do not wrap (an interval stays on one line) unless
/// they are long; a table wider than the page scrolls sideways, says so,
/// and keeps its first column in view.
fn html_table(o: &mut String, header: &[String], rows: &[Vec<String>]) {
    if table_width(header, rows) > PAGE_WIDTH {
        o.push_str("<p class=\"note\">This table is wider than the page: scroll it sideways (its first column stays in place).</p>\n<div class=\"wide scroll\"><table>\n<tr>");
    } else {
        o.push_str("<div class=\"wide\"><table>\n<tr>");
    }
    for h in header {
        o.push_str(&format!("<th>{}</th>", inline(h)));
    }
    o.push_str("</tr>\n");
    for r in rows {
        o.push_str("<tr>");
        for c in r {
            let class = if c.chars().count() > WRAP_FROM {
                " class=\"long\""
            } else {
                ""
            };
            o.push_str(&format!("<td{class}>{}</td>", inline(c)));
        }
        o.push_str("</tr>\n");
    }
    o.push_str("</table></div>\n");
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
            Block::Table { header, rows } => html_table(&mut o, header, rows),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn table(cols: usize, cell: &str) -> Block {
        Block::Table {
            header: (0..cols).map(|i| format!("h{i}")).collect(),
            rows: vec![(0..cols).map(|_| cell.to_string()).collect()],
        }
    }

    #[test]
    fn intervals_stay_on_one_line_and_wide_tables_scroll_and_say_so() {
        assert!(STYLE.contains("white-space:nowrap"));
        let narrow = html(&[table(3, "0.4965 [0.4884, 0.5041]")], "t");
        assert!(
            narrow.contains("<td>0.4965 [0.4884, 0.5041]</td>"),
            "{narrow}"
        );
        assert!(!narrow.contains("scroll it sideways"));
        assert!(narrow.contains("<div class=\"wide\"><table>"));
        // 17 interval columns do not fit the page.
        let wide = html(&[table(17, "9.92e-13 [9.65e-13, 1.020e-12]")], "t");
        assert!(wide.contains("scroll it sideways"), "{wide}");
        assert!(wide.contains("<div class=\"wide scroll\"><table>"));
        // A long cell (a run table's level list) may wrap.
        let long = "×1e-6, ".repeat(20);
        let t = html(&[table(2, &long)], "t");
        assert!(t.contains("<td class=\"long\">"), "{t}");
    }
}
