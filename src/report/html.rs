//! The reproduced report as one self-contained HTML page: the Markdown report rendered with
//! pulldown-cmark (tables and all) inside a page that carries its own style sheet, so it opens
//! anywhere without network or files beside it.

use pulldown_cmark::{Options, Parser, html};

const STYLE: &str = "body{font-family:Georgia,'DejaVu Serif',serif;max-width:60rem;margin:2rem auto;padding:0 1rem;color:#1b1b1b;line-height:1.45}\
h1,h2,h3{font-family:'Helvetica Neue',Arial,sans-serif;color:#123}h2{border-bottom:1px solid #ccd;padding-bottom:.2rem;margin-top:2.5rem}\
table{border-collapse:collapse;margin:.8rem 0;font-variant-numeric:tabular-nums}td,th{border:1px solid #ccd;padding:.2rem .6rem}th{background:#eef}\
pre{background:#f6f6fa;padding:.5rem .8rem;border-radius:4px;overflow-x:auto}code{font-family:'DejaVu Sans Mono',monospace;font-size:.92em}";

/// The HTML page of a Markdown report titled `title`.
pub fn render_html(title: &str, markdown: &str) -> String {
    let mut options = Options::empty();
    options.insert(Options::ENABLE_TABLES);
    let mut body = String::new();
    html::push_html(&mut body, Parser::new_ext(markdown, options));
    let mut escaped_title = String::new();
    for c in title.chars() {
        match c {
            '<' => escaped_title.push_str("&lt;"),
            '>' => escaped_title.push_str("&gt;"),
            '&' => escaped_title.push_str("&amp;"),
            _ => escaped_title.push(c),
        }
    }
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{escaped_title}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n{body}</body>\n</html>\n"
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
        );
        assert!(page.contains("<title>a &lt; b</title>"));
        assert!(page.contains("<table>") && page.contains("<td>1</td>"));
        assert!(page.contains("<pre><code class=\"language-text\">+1.0"));
        assert!(
            !page.contains("http"),
            "self-contained: no external resources"
        );
    }
}
