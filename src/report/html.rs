//! The reproduced report as one self-contained HTML page: the Markdown report rendered with
//! pulldown-cmark (tables and all) inside a page that carries its own style sheet, with every
//! figure the Markdown links drawn inline as SVG, so it opens anywhere without network or
//! files beside it.

use std::collections::BTreeMap;

use pulldown_cmark::{CowStr, Event, Options, Parser, Tag, TagEnd, html};

const STYLE: &str = "body{font-family:Georgia,'DejaVu Serif',serif;max-width:60rem;margin:2rem auto;padding:0 1rem;color:#1b1b1b;line-height:1.45}\
h1,h2,h3{font-family:'Helvetica Neue',Arial,sans-serif;color:#123}h2{border-bottom:1px solid #ccd;padding-bottom:.2rem;margin-top:2.5rem}\
table{border-collapse:collapse;margin:.8rem 0;font-variant-numeric:tabular-nums}td,th{border:1px solid #ccd;padding:.2rem .6rem}th{background:#eef}\
pre{background:#f6f6fa;padding:.5rem .8rem;border-radius:4px;overflow-x:auto}code{font-family:'DejaVu Sans Mono',monospace;font-size:.92em}\
figure{margin:1.5rem 0;text-align:center;break-inside:avoid}figure svg{max-width:100%;height:auto;border:1px solid #eee}figcaption{font-style:italic;margin-top:.3rem}\
a{color:#124;text-decoration:none}a:hover{text-decoration:underline}\
.simulated{position:fixed;top:0;left:0;right:0;z-index:10;background:#a3001b;color:#fff;text-align:center;font:bold .9rem 'Helvetica Neue',Arial,sans-serif;padding:.25rem;letter-spacing:.03em}\
.simulated+h1{margin-top:3rem}\
code{white-space:nowrap}pre code{white-space:pre}\
@media print{body{max-width:none;margin:0;font-size:10.5pt}h2{break-before:page}h1,h2,h3,h4{break-after:avoid}\
table,pre,tr{break-inside:avoid}p:has(+table),p:has(+pre){break-after:avoid}figure{break-inside:avoid}\
.simulated{position:static;font-size:8pt;padding:.1rem}.simulated+h1{margin-top:1rem}}";

/// The print page: A4 with room for the running header and the page number in its margins.
const PAGE: &str = "@page{size:A4;margin:18mm 14mm 16mm 14mm;\
@bottom-right{content:\"Page \" counter(page) \" of \" counter(pages);font:9pt 'Helvetica Neue',Arial,sans-serif;color:#445}";

/// The anchor of a section number: `2.2.1` → `s-2.2.1`.
fn anchor(number: &str) -> String {
    format!("s-{number}")
}

/// The section number a heading or a contents line starts with, if any.
fn leading_number(text: &str) -> Option<&str> {
    crate::syntax::section_number(text).map(|(number, _)| number)
}

/// Gives every numbered heading the anchor of its number and makes every numbered line of
/// the contents a link to it, so that a long report can be read by its contents.
fn link_sections<'a>(events: Vec<Event<'a>>) -> Vec<Event<'a>> {
    let mut out: Vec<Event<'a>> = Vec::with_capacity(events.len());
    let mut in_contents = false;
    let mut k = 0;
    while k < events.len() {
        match &events[k] {
            Event::Start(Tag::Heading { level, .. }) => {
                let text = match events.get(k + 1) {
                    Some(Event::Text(t)) => t.to_string(),
                    _ => String::new(),
                };
                in_contents = text == "Contents";
                let id = leading_number(&text).map(|n| CowStr::from(anchor(n)));
                out.push(Event::Start(Tag::Heading {
                    level: *level,
                    id,
                    classes: Vec::new(),
                    attrs: Vec::new(),
                }));
            }
            Event::Text(t) if in_contents => match leading_number(t) {
                Some(number) => {
                    out.push(Event::Start(Tag::Link {
                        link_type: pulldown_cmark::LinkType::Inline,
                        dest_url: CowStr::from(format!("#{}", anchor(number))),
                        title: CowStr::from(""),
                        id: CowStr::from(""),
                    }));
                    out.push(events[k].clone());
                    out.push(Event::End(TagEnd::Link));
                }
                None => out.push(events[k].clone()),
            },
            other => out.push(other.clone()),
        }
        k += 1;
    }
    out
}

fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
    out
}

/// Whether a link target may stay a link: an anchor in the page, a relative path, or an
/// `https:`/`http:`/`mailto:` address. Every other scheme (`javascript:`, `data:`, `vbscript:`,
/// `file:` …), in any case and with any white space or control characters mixed in, is not.
fn safe_link(dest: &str) -> bool {
    scheme(dest).is_none_or(|s| matches!(s.as_str(), "https" | "http" | "mailto"))
}

/// The scheme of a link target (`javascript` of ` JaVa\tScript:x`), read as a browser does:
/// white space and control characters dropped, case ignored; `None` for a relative target.
fn scheme(dest: &str) -> Option<String> {
    let cleaned: String = dest
        .chars()
        .filter(|c| !c.is_whitespace() && !c.is_control())
        .collect::<String>()
        .to_ascii_lowercase();
    match cleaned.find([':', '/', '?', '#']) {
        Some(i) if cleaned.as_bytes()[i] == b':' => Some(cleaned[..i].to_string()),
        _ => None,
    }
}

/// `<br>`, `<br/>` or `<br />`, in any case: the one piece of raw HTML the report keeps.
fn is_line_break(raw: &str) -> bool {
    let tag: String = raw.chars().filter(|c| !c.is_whitespace()).collect();
    matches!(tag.to_ascii_lowercase().as_str(), "<br>" | "<br/>")
}

/// Makes the events of a Markdown text safe to show: raw HTML (which in the report can only
/// come from campaign text) becomes text that shows its characters, but for a line break, a link with an unsafe
/// target becomes its text, and an image that is neither one of the run's figures nor a
/// relative path (the page loads nothing from elsewhere) becomes its alt text. Nothing a campaign writes can then add an element, an attribute or a script.
fn sanitise<'a>(events: Vec<Event<'a>>, svgs: &BTreeMap<String, &str>) -> Vec<Event<'a>> {
    let mut out = Vec::with_capacity(events.len());
    // Whether each open link or image was kept, to drop the matching end.
    let mut kept: Vec<bool> = Vec::new();
    for event in events {
        match event {
            // A line break inside a table cell (the summary's polynomials, one coefficient a
            // line) is the one tag the report's own Markdown writes; it adds no element a
            // campaign could use, and is kept as the break it means.
            Event::InlineHtml(raw) if is_line_break(&raw) => out.push(Event::HardBreak),
            Event::Html(raw) | Event::InlineHtml(raw) => out.push(Event::Text(raw)),
            Event::Start(Tag::Link { ref dest_url, .. }) => {
                let keep = safe_link(dest_url);
                kept.push(keep);
                if keep {
                    out.push(event);
                }
            }
            Event::Start(Tag::Image { ref dest_url, .. }) => {
                let keep = svgs.contains_key(dest_url.as_ref()) || scheme(dest_url).is_none();
                kept.push(keep);
                if keep {
                    out.push(event);
                }
            }
            Event::End(TagEnd::Link) | Event::End(TagEnd::Image) => {
                if kept.pop().unwrap_or(false) {
                    out.push(event);
                }
            }
            other => out.push(other),
        }
    }
    out
}

/// Replaces every image whose target is a key of `svgs` by a `<figure>` holding the SVG and
/// its alt text as the caption; a paragraph that holds nothing but such an image is dropped
/// around it (a figure may not sit inside a paragraph).
fn inline_figures<'a>(events: Vec<Event<'a>>, svgs: &BTreeMap<String, &str>) -> Vec<Event<'a>> {
    let mut out: Vec<Event<'a>> = Vec::with_capacity(events.len());
    let mut k = 0;
    while k < events.len() {
        let figure_at = |i: usize| match events.get(i) {
            Some(Event::Start(Tag::Image { dest_url, .. })) => svgs.get(dest_url.as_ref()).copied(),
            _ => None,
        };
        let alone = matches!(events.get(k), Some(Event::Start(Tag::Paragraph)))
            && figure_at(k + 1).is_some();
        let start = if alone { k + 1 } else { k };
        let Some(svg) = figure_at(start) else {
            out.push(events[k].clone());
            k += 1;
            continue;
        };
        let mut caption = String::new();
        let mut end = start + 1;
        while end < events.len() && !matches!(events[end], Event::End(TagEnd::Image)) {
            if let Event::Text(t) | Event::Code(t) = &events[end] {
                caption.push_str(t);
            }
            end += 1;
        }
        out.push(Event::Html(CowStr::from(format!(
            "<figure>\n{svg}\n<figcaption>{}</figcaption>\n</figure>\n",
            escape(&caption)
        ))));
        k = end + 1;
        if alone && matches!(events.get(k), Some(Event::End(TagEnd::Paragraph))) {
            k += 1;
        } else if alone {
            // The paragraph goes on after the figure: reopen it there.
            out.push(Event::Start(Tag::Paragraph));
        }
    }
    out
}

/// A CSS string literal of `text`.
fn css_string(text: &str) -> String {
    let mut out = String::from("\"");
    for c in text.chars() {
        match c {
            '"' | '\\' => {
                out.push('\\');
                out.push(c);
            }
            '\n' | '\r' => out.push(' '),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The HTML page of a Markdown report titled `title`, with the figures `svgs` (by the path
/// the Markdown links, `figures/<name>.svg`) drawn inline, and `banner` (the data were
/// simulated) fixed at the top of the window. Printed, every page carries `running_header`
/// (the document it reproduces), its number and, for simulated data, the banner's mark.
pub fn render_html(
    title: &str,
    markdown: &str,
    svgs: &BTreeMap<String, &str>,
    banner: Option<&str>,
    running_header: &str,
) -> String {
    let mut options = Options::empty();
    options.insert(Options::ENABLE_TABLES);
    let events: Vec<Event> = Parser::new_ext(markdown, options).collect();
    let mut body = String::new();
    html::push_html(
        &mut body,
        link_sections(inline_figures(sanitise(events, svgs), svgs)).into_iter(),
    );
    let escaped_title = escape(title);
    let banner = banner
        .map(|b| {
            format!(
                "<div class=\"simulated\" role=\"note\">{}</div>\n",
                escape(b)
            )
        })
        .unwrap_or_default();
    // `</` cannot occur in the header's CSS: `<` is escaped as a CSS code point.
    let header = css_string(running_header).replace('<', "\\3c ");
    // Printed, the banner stands once at the top; every page's margin says it again.
    let simulated = if banner.is_empty() {
        ""
    } else {
        "@top-right{content:\"SIMULATED DATA\";font:bold 9pt 'Helvetica Neue',Arial,sans-serif;color:#a3001b}"
    };
    let page = format!(
        "{PAGE}@top-left{{content:{header};font:9pt 'Helvetica Neue',Arial,sans-serif;color:#445}}{simulated}}}"
    );
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{escaped_title}</title>\n<style>{STYLE}{page}</style>\n</head>\n<body>\n{banner}{body}</body>\n</html>\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_and_code_become_html_and_the_title_is_escaped() {
        let page = render_html(
            "a < b",
            "# T\n\n| a | b |\n| --- | --- |\n| 1 | 2 |\n\n```text\n+1.0\n```\n",
            &BTreeMap::new(),
            None,
            "T",
        );
        assert!(page.contains("<title>a &lt; b</title>"));
        assert!(page.contains("<table>") && page.contains("<td>1</td>"));
        assert!(page.contains("<pre><code class=\"language-text\">+1.0"));
        assert!(
            !page.contains("http"),
            "self-contained: no external resources"
        );
    }

    #[test]
    fn a_line_break_in_a_cell_is_a_break_and_other_markup_stays_text() {
        let page = render_html(
            "t",
            "| a |\n| --- |\n| c₀ 1<br>c₁ 2 |\n| x <BR /> y |\n| <b>bold</b> <br onclick=1> |\n",
            &BTreeMap::new(),
            None,
            "T",
        );
        assert!(page.contains("<td>c₀ 1<br />"), "{page}");
        assert!(page.contains("<td>x <br />"), "{page}");
        assert!(
            !page.contains("&lt;br&gt;") && !page.contains("&lt;BR"),
            "{page}"
        );
        assert!(page.contains("&lt;b&gt;bold&lt;/b&gt;"), "{page}");
        assert!(page.contains("&lt;br onclick=1&gt;"), "{page}");
    }

    #[test]
    fn linked_figures_are_drawn_inline_with_their_caption_and_others_stay_links() {
        let svgs = BTreeMap::from([("figures/a.svg".to_string(), "<svg id=\"a\"></svg>")]);
        let page = render_html(
            "t",
            "Text.\n\n![Figure 1: Applied & measured fields](figures/a.svg)\n\nMore ![b](figures/b.svg) text.\n",
            &svgs,
            None,
            "T",
        );
        assert!(page.contains("<figure>\n<svg id=\"a\"></svg>\n<figcaption>Figure 1: Applied &amp; measured fields</figcaption>\n</figure>"));
        assert!(
            !page.contains("<p><figure>"),
            "no figure inside a paragraph"
        );
        assert!(
            page.contains("<img src=\"figures/b.svg\""),
            "an unknown figure stays a link"
        );
        assert!(page.contains("<p>Text.</p>") && page.contains("text.</p>"));
    }

    #[test]
    fn numbered_headings_get_anchors_and_the_contents_link_to_them() {
        let page = render_html(
            "t",
            "# Title\n\n## Contents\n\n- 1 Introduction\n  - 2.2.1 Calibration\n\n## 1 Introduction\n\n#### 2.2.1 Calibration (`x`)\n\n- 3 not a link outside the contents\n",
            &BTreeMap::new(),
            None,
            "T",
        );
        assert!(
            page.contains("<h2 id=\"s-1\">1 Introduction</h2>"),
            "{page}"
        );
        assert!(page.contains("<h4 id=\"s-2.2.1\">2.2.1 Calibration"));
        assert!(page.contains("<a href=\"#s-1\">1 Introduction</a>"));
        assert!(page.contains("<a href=\"#s-2.2.1\">2.2.1 Calibration</a>"));
        assert!(page.contains("<li>3 not a link outside the contents</li>"));
        assert!(page.contains("<h1>Title</h1>"));
    }
}
