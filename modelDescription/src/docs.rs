//! `documentation/index.html`: a readable page generated from the same table as the XML.
//!
//! Every text taken from the table goes through [`escape_html`] before it is placed in the
//! page. An FMU can add its own content with [`DocContent`]: an HTML fragment (equations, sign
//! convention, parameter sources), written by the FMU's authors and compiled into the packaging
//! binary, and figures that are shown when their image is an entry of the archive.
//!
//! The variable table stays the single source of the variable list: the fragment refers to a
//! variable as `<var>name</var>`, which must name a row of the table (checked) and is turned
//! into a link to that row.

use std::fmt::Write as _;

use crate::error::DescriptionError;
use crate::units;
use crate::validate::check_table;
use crate::variables::{BaseType, ModelInfo, Range, Variable, value_reference};
use crate::xml::{GENERATION_TOOL, causality_name, format_real, initial_name, variability_name};

/// Path of the generated page inside the archive.
pub const INDEX_ENTRY: &str = "documentation/index.html";
/// Path of the icon inside the archive: FMI 2.0 tools show `model.png` at the archive root.
pub const ICON_ENTRY: &str = "model.png";

/// Escapes `& < > " '` for HTML text and attribute values.
pub fn escape_html(text: &str) -> String {
    quick_xml::escape::escape(text).into_owned()
}

fn number(x: f64) -> String {
    format_real(x).unwrap_or_else(|| x.to_string())
}

/// A range in mathematical notation: `[0, 1]`, `(0, ∞)`, `≥ 0`, or empty for no bounds.
pub fn range_text(range: &Range) -> String {
    let lower = if range.min_exclusive { '(' } else { '[' };
    match (range.min, range.max) {
        (None, None) => String::new(),
        (Some(lo), Some(hi)) => format!("{lower}{}, {}]", number(lo), number(hi)),
        (Some(lo), None) if range.min_exclusive => format!("> {}", number(lo)),
        (Some(lo), None) => format!("≥ {}", number(lo)),
        (None, Some(hi)) => format!("≤ {}", number(hi)),
    }
}

fn start_text<M>(var: &Variable<M>) -> String {
    match (var.start, var.base_type()) {
        (None, _) => String::new(),
        (Some(s), BaseType::Real) => number(s),
        (Some(s), BaseType::Integer) => format!("{}", s as i64),
        (Some(s), BaseType::Boolean) => (s != 0.0).to_string(),
    }
}

/// A figure of the page: an image inside the archive (under `documentation/`) and its caption.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Figure<'a> {
    /// Path inside the archive, e.g. `documentation/plot.png`.
    pub path: &'a str,
    /// Caption (plain text, escaped).
    pub caption: &'a str,
}

/// FMU-specific content of the page, in addition to what the table and [`ModelInfo`] give.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DocContent<'a> {
    /// An HTML fragment (e.g. `<h2>Equations</h2>…`) placed after the overview. It is the
    /// FMU authors' own text (typically `include_str!` of a file in the FMU crate), so it is
    /// inserted as HTML; [`check_fragment`] rejects what does not belong in a fragment, and
    /// every `<var>name</var>` must name a variable of the table.
    pub sections: &'a str,
    /// Figures, shown in this order when their `path` is an entry of the archive (so the first
    /// packaging pass, before the plots exist, still gives a valid page).
    pub figures: &'a [Figure<'a>],
}

fn fragment_error(reason: String) -> DescriptionError {
    DescriptionError::InvalidText {
        context: "documentation fragment".to_string(),
        reason,
    }
}

/// The names in `<var>…</var>` of a fragment, in order.
fn var_names(fragment: &str) -> Result<Vec<&str>, DescriptionError> {
    let mut names = Vec::new();
    let mut rest = fragment;
    while let Some(i) = rest.find("<var>") {
        let after = &rest[i + "<var>".len()..];
        let end = after
            .find("</var>")
            .ok_or_else(|| fragment_error("<var> without </var>".to_string()))?;
        names.push(&after[..end]);
        rest = &after[end + "</var>".len()..];
    }
    Ok(names)
}

/// Checks an FMU's HTML fragment: none of the tags `<!DOCTYPE`, `<html`, `<head`, `<body`,
/// `<script`, `<style`, `<iframe` (the fragment is trusted text of the FMU's authors, so this
/// guards against mistakes, it is no sanitizer), no control characters, and every
/// `<var>name</var>` names a variable of `vars`.
pub fn check_fragment<M>(fragment: &str, vars: &[Variable<M>]) -> Result<(), DescriptionError> {
    let lower = fragment.to_ascii_lowercase();
    for tag in [
        "<!doctype", "<html", "</html", "<head", "</head", "<body", "</body", "<script", "<style",
        "<iframe",
    ] {
        if lower.contains(tag) {
            return Err(fragment_error(format!("must not contain {tag}…>")));
        }
    }
    if let Some(c) = fragment
        .chars()
        .find(|c| c.is_control() && !matches!(c, '\n' | '\t' | '\r'))
    {
        return Err(fragment_error(format!("control character U+{:04X}", c as u32)));
    }
    for name in var_names(fragment)? {
        if !vars.iter().any(|v| v.name == name) {
            return Err(fragment_error(format!(
                "<var>{name}</var> names no variable of the table"
            )));
        }
    }
    Ok(())
}

/// The anchor of a variable's row in the table.
fn row_id(name: &str) -> String {
    let safe: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '_' || c == '-' { c } else { '.' })
        .collect();
    format!("var-{safe}")
}

/// The fragment with every `<var>name</var>` linked to the variable's row.
fn link_vars(fragment: &str) -> String {
    let mut out = String::with_capacity(fragment.len() + 256);
    let mut rest = fragment;
    while let Some(i) = rest.find("<var>") {
        out.push_str(&rest[..i]);
        let after = &rest[i + "<var>".len()..];
        let Some(end) = after.find("</var>") else { break };
        let name = &after[..end];
        let _ = write!(out, "<a href=\"#{}\"><var>{name}</var></a>", escape_html(&row_id(name)));
        rest = &after[end + "</var>".len()..];
    }
    out.push_str(rest);
    out
}

/// `documentation/plot.png` → `plot.png` (relative to `documentation/index.html`).
fn relative_to_documentation(path: &str) -> Result<&str, DescriptionError> {
    path.strip_prefix("documentation/")
        .filter(|rel| !rel.is_empty())
        .ok_or_else(|| {
            fragment_error(format!("figure {path:?} must be a file under documentation/"))
        })
}

const STYLE: &str = "body{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em}\
table{border-collapse:collapse;margin:1em 0}\
th,td{border:1px solid #bbb;padding:.3em .6em;text-align:left;vertical-align:top}\
th{background:#eee}td.num{font-family:monospace}\
pre.eq{background:#f6f6f6;padding:.6em 1em;border-left:3px solid #bbb;overflow-x:auto}\
img.icon{float:right;width:128px;height:128px;margin:0 0 1em 1em}\
figure{margin:1em 0}figure img{max-width:100%}figcaption{font-size:.9em;color:#333}\
tr:target{background:#ffd}";

/// The HTML page for the table, or the table's validation error. The page of an FMU without
/// its own content; see [`documentation_page`].
pub fn documentation_html<M>(
    info: &ModelInfo,
    vars: &[Variable<M>],
    guid: &str,
) -> Result<String, DescriptionError> {
    documentation_page(info, vars, guid, &DocContent::default(), &[])
}

/// The HTML page: overview, the FMU's own sections (`content.sections`), the variable table,
/// the figures of `content` whose image is in `archive`, the default experiment, the log
/// categories, and links to the other files under `documentation/`.
///
/// `archive`: the paths of the other entries of the archive. `model.png` among them is shown
/// as the icon.
pub fn documentation_page<M>(
    info: &ModelInfo,
    vars: &[Variable<M>],
    guid: &str,
    content: &DocContent,
    archive: &[&str],
) -> Result<String, DescriptionError> {
    documentation_page_for(info, vars, guid, content, archive, &FMI2_PAGE)
}

/// What the page says about its edition: the interface line, the name of the identification
/// string, the archive path of the icon.
pub struct PageEdition {
    pub interface: &'static str,
    pub id_label: &'static str,
    pub icon: &'static str,
}

/// The FMI 2.0 edition's page.
pub const FMI2_PAGE: PageEdition = PageEdition { interface: "FMI 2.0 Co-Simulation", id_label: "GUID", icon: ICON_ENTRY };
/// The FMI 3.0 edition's page (`dist/fmi3/`).
pub const FMI3_PAGE: PageEdition = PageEdition {
    interface: "FMI 3.0 Co-Simulation and Model Exchange",
    id_label: "instantiationToken",
    icon: crate::terminals::ICON_ENTRY,
};

/// [`documentation_page`] for an edition.
pub fn documentation_page_for<M>(
    info: &ModelInfo,
    vars: &[Variable<M>],
    guid: &str,
    content: &DocContent,
    archive: &[&str],
    edition: &PageEdition,
) -> Result<String, DescriptionError> {
    check_table(info, vars)?;
    check_fragment(content.sections, vars)?;
    let figures: Vec<(&str, &Figure)> = content
        .figures
        .iter()
        .map(|f| relative_to_documentation(f.path).map(|rel| (rel, f)))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .filter(|(_, f)| archive.contains(&f.path))
        .collect();
    let e = escape_html;
    let mut h = String::new();
    // `write!` into a String cannot fail.
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{name}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
        name = e(info.model_name),
    );
    if archive.contains(&edition.icon) {
        let _ = writeln!(h, "<img class=\"icon\" src=\"../{}\" alt=\"icon of {}\">", edition.icon, e(info.model_name));
    }
    let _ = write!(
        h,
        "<h1>{name}</h1>\n<p>{desc}</p>\n",
        name = e(info.model_name),
        desc = e(info.description),
    );
    h.push_str("<table>\n");
    for (key, value) in [
        ("Interface", edition.interface),
        ("Model identifier", info.model_identifier),
        ("Version", info.version),
        ("Author", info.author),
        ("Copyright", info.copyright),
        ("License", info.license),
        (edition.id_label, guid),
        ("Generated by", GENERATION_TOOL),
    ] {
        let _ = writeln!(h, "<tr><th>{key}</th><td>{}</td></tr>", e(value));
    }
    h.push_str("</table>\n");

    if !content.sections.is_empty() {
        h.push_str(&link_vars(content.sections));
        if !content.sections.ends_with('\n') {
            h.push('\n');
        }
    }

    h.push_str(
        "<h2 id=\"variables\">Variables</h2>\n<table>\n<tr><th>VR</th><th>Name</th><th>Causality</th>\
                <th>Variability</th><th>Initial</th><th>Type</th><th>Unit</th><th>Start</th>\
                <th>Range</th><th>Description</th></tr>\n",
    );
    for (i, var) in vars.iter().enumerate() {
        let unit = match var.unit {
            Some(u) => {
                let title = units::find(u).map(|d| d.description).unwrap_or("");
                format!("<span title=\"{}\">{}</span>", e(title), e(u))
            }
            None => String::new(),
        };
        let _ = writeln!(
            h,
            "<tr id=\"{id}\"><td class=\"num\">{vr}</td><td><code>{name}</code></td><td>{c}</td><td>{v}</td>\
             <td>{init}</td><td>{ty:?}</td><td>{unit}</td><td class=\"num\">{start}</td>\
             <td class=\"num\">{range}</td><td>{desc}</td></tr>",
            id = e(&row_id(var.name)),
            vr = value_reference(i),
            name = e(var.name),
            c = causality_name(var.causality),
            v = variability_name(var.variability),
            init = var.initial.map(initial_name).unwrap_or(""),
            ty = var.base_type(),
            start = e(&start_text(var)),
            range = e(&range_text(&var.range)),
            desc = e(var.description),
        );
    }
    h.push_str("</table>\n");

    if !figures.is_empty() {
        h.push_str("<h2 id=\"plots\">Plots</h2>\n");
        for (rel, fig) in &figures {
            let _ = writeln!(
                h,
                "<figure><img src=\"{src}\" alt=\"{cap}\"><figcaption>{cap}</figcaption></figure>",
                src = e(rel),
                cap = e(fig.caption),
            );
        }
    }

    let de = &info.default_experiment;
    let _ = write!(
        h,
        "<h2>Default experiment</h2>\n<p>Start time {} s, stop time {} s, \
         communication step size {} s, tolerance {}.</p>\n",
        number(de.start_time),
        number(de.stop_time),
        number(de.step_size),
        number(de.tolerance),
    );
    if !info.log_categories.is_empty() {
        h.push_str(
            "<h2>Log categories</h2>\n<table>\n<tr><th>Name</th><th>Description</th></tr>\n",
        );
        for cat in info.log_categories {
            let _ = writeln!(
                h,
                "<tr><td><code>{}</code></td><td>{}</td></tr>",
                e(cat.name),
                e(cat.description)
            );
        }
        h.push_str("</table>\n");
    }

    let mut documents: Vec<&str> = archive
        .iter()
        .filter_map(|p| p.strip_prefix("documentation/"))
        .filter(|rel| {
            !rel.is_empty()
                && format!("documentation/{rel}") != INDEX_ENTRY
                && !figures.iter().any(|(f, _)| f == rel)
        })
        .collect();
    documents.sort_unstable();
    if !documents.is_empty() {
        h.push_str("<h2>Further documentation in this FMU</h2>\n<ul>\n");
        for rel in documents {
            let _ = writeln!(h, "<li><a href=\"{0}\">{0}</a></li>", e(rel));
        }
        h.push_str("</ul>\n");
    }
    h.push_str("</body>\n</html>\n");
    Ok(h)
}
