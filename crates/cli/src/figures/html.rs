//! The figures as one self-contained page to read in a browser (`index.html`): the same
//! [`Figure`]s the SVG and PNG files draw, as interactive charts (uPlot 1.6.32, vendored from npm
//! in `assets/uplot` with its MIT licence, embedded in the page: no network, no server).
//!
//! Each panel is a chart with zoom (drag; double-click resets), pan of the zoomed range (the
//! axis drag of uPlot), the value of every series under the cursor in its legend, and one time
//! axis for all: the cursor and the zoom follow across the panels. A row of toggles hides or
//! shows a series (a controller, the truth) in every chart at once. A line with more points than
//! [`BUCKETS`] columns keeps each column's minimum and maximum (the figures' own decimation), so
//! no spike is lost; the CSVs the command wrote are linked for the full data. Tables (the
//! metrics) sort by a click on a column's header. The figures' data travels gzip-compressed in
//! base64 (about a third of its JSON), inflated by the browser's own `DecompressionStream`.

use std::fmt::Write as _;

use super::encode::{gzip_base64, short};
use super::render::decimate;
use super::{Figure, Series};

static UPLOT_JS: &str = include_str!("../../../../assets/uplot/uPlot.iife.min.js");
static UPLOT_CSS: &str = include_str!("../../../../assets/uplot/uPlot.min.css");

/// Columns a line is decimated to (two points each at most): about a pixel each on the page.
pub const BUCKETS: usize = 1000;

/// A table on the page.
pub struct Table {
    pub title: String,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
    /// A line under the table (units, what was run).
    pub note: String,
}

/// What a page shows.
pub struct Page<'a> {
    pub title: String,
    /// A paragraph under the title.
    pub intro: String,
    /// Files beside the page (text, relative path): the full data, other pages.
    pub links: Vec<(String, String)>,
    pub tables: Vec<Table>,
    pub figures: &'a [Figure],
    /// What was run, shown as it was given (a scenario's TOML, the parameters).
    pub source: Option<(String, String)>,
    /// A command's Markdown summary, shown with its tables sortable.
    pub markdown: Option<String>,
    /// A URDF arm's 3-D view over the run ([`super::view3d::data`]).
    pub view: Option<serde_json::Value>,
}

/// A command's Markdown (headings, paragraphs, tables) as HTML, its tables sortable.
fn markdown_html(md: &str) -> String {
    let mut h = String::new();
    let mut paragraph: Vec<&str> = Vec::new();
    let mut table: Vec<Vec<String>> = Vec::new();
    let flush_paragraph = |h: &mut String, p: &mut Vec<&str>| {
        if !p.is_empty() {
            let _ = writeln!(h, "<p>{}</p>", escape(&p.join(" ")));
            p.clear();
        }
    };
    let flush_table = |h: &mut String, t: &mut Vec<Vec<String>>| {
        if t.is_empty() {
            return;
        }
        h.push_str("<table class=\"sortable\">\n<thead><tr>");
        for c in &t[0] {
            let _ = write!(h, "<th>{}</th>", escape(c));
        }
        h.push_str("</tr></thead>\n<tbody>\n");
        for row in &t[1..] {
            h.push_str("<tr>");
            for c in row {
                let _ = write!(h, "<td>{}</td>", escape(c));
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</tbody>\n</table>\n");
        t.clear();
    };
    for line in md.lines() {
        let l = line.trim();
        if l.starts_with('|') {
            flush_paragraph(&mut h, &mut paragraph);
            let cells: Vec<String> = l
                .trim_matches('|')
                .split('|')
                .map(|c| c.trim().replace('`', ""))
                .collect();
            // The separator row under the header.
            if !cells
                .iter()
                .all(|c| !c.is_empty() && c.chars().all(|ch| "-: ".contains(ch)))
            {
                table.push(cells);
            }
            continue;
        }
        flush_table(&mut h, &mut table);
        if l.is_empty() {
            flush_paragraph(&mut h, &mut paragraph);
        } else if let Some(title) = l.strip_prefix('#') {
            flush_paragraph(&mut h, &mut paragraph);
            let _ = writeln!(
                h,
                "<h2>{}</h2>",
                escape(title.trim_start_matches('#').trim())
            );
        } else {
            paragraph.push(l);
        }
    }
    flush_table(&mut h, &mut table);
    flush_paragraph(&mut h, &mut paragraph);
    h
}

/// Writes `index.html` into `staging`: the command's figures interactive, its Markdown summary
/// with sortable tables, a URDF arm's 3-D view if given, and a link to every other file it
/// writes (the full data).
pub fn write_index(
    staging: &mut crate::output::Staging,
    title: String,
    intro: String,
    figures: &[Figure],
    markdown: Option<String>,
    view: Option<serde_json::Value>,
) -> anyhow::Result<()> {
    let links = staging
        .files()
        .iter()
        .map(|f| f.display().to_string())
        .filter(|f| f != "index.html")
        .map(|f| (f.clone(), f))
        .collect();
    let html = page(&Page {
        title,
        intro,
        links,
        tables: Vec::new(),
        figures,
        source: None,
        markdown,
        view,
    });
    staging.write_with("index.html", |w| w.write_all(html.as_bytes()))
}

/// Text for HTML.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A JSON string.
fn json_str(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into())
}

/// Numbers as a JSON array, to 6 significant digits ([`short`]), non-finite ones as `null` (a
/// gap).
fn numbers(out: &mut String, v: impl Iterator<Item = f64>) {
    out.push('[');
    for (i, x) in v.enumerate() {
        comma(out, i);
        if x.is_finite() {
            let _ = write!(out, "{}", short(x));
        } else {
            out.push_str("null");
        }
    }
    out.push(']');
}

/// A line's label, colour and dash, opening its JSON object.
fn style_json(out: &mut String, s: &Series) {
    let c = s.color;
    let _ = write!(
        out,
        "{{\"label\":{},\"color\":\"#{:02x}{:02x}{:02x}\",\"dash\":{}",
        json_str(&s.label),
        c.0,
        c.1,
        c.2,
        s.dash
            .map_or("null".to_string(), |(a, b)| format!("[{a},{b}]"))
    );
}

fn series_json(out: &mut String, s: &Series) {
    let points = decimate(&s.points, BUCKETS);
    style_json(out, s);
    out.push_str(",\"x\":");
    numbers(out, points.iter().map(|p| p.0));
    out.push_str(",\"y\":");
    numbers(out, points.iter().map(|p| p.1));
    if !s.band.is_empty() {
        let lows: Vec<(f64, f64)> = s.band.iter().map(|b| (b.0, b.1)).collect();
        let highs: Vec<(f64, f64)> = s.band.iter().map(|b| (b.0, b.2)).collect();
        let (lows, highs) = (decimate(&lows, BUCKETS), decimate(&highs, BUCKETS));
        out.push_str(",\"band\":{\"lx\":");
        numbers(out, lows.iter().map(|p| p.0));
        out.push_str(",\"low\":");
        numbers(out, lows.iter().map(|p| p.1));
        out.push_str(",\"hx\":");
        numbers(out, highs.iter().map(|p| p.0));
        out.push_str(",\"high\":");
        numbers(out, highs.iter().map(|p| p.1));
        out.push('}');
    }
    out.push('}');
}

/// The columns of a panel whose lines all share one time axis `t` (the usual case): each of at
/// most [`BUCKETS`] columns of samples gives two points, at its first and its middle time, and
/// each line's minimum and maximum over the column at them, in the order they occur: what a
/// screen column shows, no extreme lost. `None` when the lines' times differ.
fn shared_columns(series: &[Series]) -> Option<(Vec<f64>, Vec<Vec<f64>>)> {
    let first = series.first()?;
    let t: Vec<f64> = first.points.iter().map(|p| p.0).collect();
    let mut lines: Vec<Vec<f64>> = Vec::new();
    for s in series {
        if s.points.len() != t.len() || s.points.iter().zip(&t).any(|(p, x)| p.0 != *x) {
            return None;
        }
        lines.push(s.points.iter().map(|p| p.1).collect());
        if !s.band.is_empty() {
            if s.band.len() != t.len() || s.band.iter().zip(&t).any(|(b, x)| b.0 != *x) {
                return None;
            }
            lines.push(s.band.iter().map(|b| b.2).collect());
            lines.push(s.band.iter().map(|b| b.1).collect());
        }
    }
    if t.len() <= 2 * BUCKETS {
        return Some((t, lines));
    }
    let size = t.len().div_ceil(BUCKETS);
    let mut x = Vec::with_capacity(2 * BUCKETS);
    let mut out = vec![Vec::with_capacity(2 * BUCKETS); lines.len()];
    for start in (0..t.len()).step_by(size) {
        let end = (start + size).min(t.len());
        x.push(t[start]);
        x.push(t[(start + end) / 2]);
        for (line, o) in lines.iter().zip(out.iter_mut()) {
            let column = &line[start..end];
            let (mut lo, mut hi) = (0, 0);
            for (i, v) in column.iter().enumerate() {
                // A NaN is a gap: it wins the column, so the gap shows.
                if v.is_nan() || (!column[lo].is_nan() && *v < column[lo]) {
                    lo = i;
                }
                if v.is_nan() || (!column[hi].is_nan() && *v > column[hi]) {
                    hi = i;
                }
            }
            o.push(column[lo.min(hi)]);
            o.push(column[lo.max(hi)]);
        }
    }
    Some((x, out))
}

/// A comma before every item but the first (`i` is the item's index).
fn comma(out: &mut String, i: usize) {
    if i > 0 {
        out.push(',');
    }
}

/// The figures as JSON for the page's script.
fn figures_json(figures: &[Figure]) -> String {
    let mut out = String::from("[");
    for (i, f) in figures.iter().enumerate() {
        comma(&mut out, i);
        let _ = write!(
            out,
            "{{\"stem\":{},\"title\":{},\"x_label\":{},\"log_x\":{},\"log_y\":{},\"panels\":[",
            json_str(&f.stem),
            json_str(&f.title),
            json_str(&f.x_label),
            f.log_x,
            f.log_y
        );
        let mut last_x: Option<Vec<f64>> = None;
        for (k, p) in f.panels.iter().enumerate() {
            comma(&mut out, k);
            let _ = write!(
                out,
                "{{\"title\":{},\"y_label\":{},",
                json_str(&p.title),
                json_str(&p.y_label)
            );
            if let Some((x, lines)) = shared_columns(&p.series) {
                // A panel on the same columns as the one before says so instead of repeating them.
                if last_x.as_ref() == Some(&x) {
                    out.push_str("\"x\":\"previous\"");
                } else {
                    out.push_str("\"x\":");
                    numbers(&mut out, x.iter().copied());
                }
                last_x = Some(x);
                out.push_str(",\"series\":[");
                let mut line = lines.into_iter();
                for (m, s) in p.series.iter().enumerate() {
                    comma(&mut out, m);
                    style_json(&mut out, s);
                    out.push_str(",\"y\":");
                    numbers(&mut out, line.next().unwrap_or_default().into_iter());
                    if !s.band.is_empty() {
                        out.push_str(",\"band\":{\"high\":");
                        numbers(&mut out, line.next().unwrap_or_default().into_iter());
                        out.push_str(",\"low\":");
                        numbers(&mut out, line.next().unwrap_or_default().into_iter());
                        out.push('}');
                    }
                    out.push('}');
                }
                out.push_str("]}");
                continue;
            }
            last_x = None;
            out.push_str("\"series\":[");
            for (m, s) in p.series.iter().enumerate() {
                comma(&mut out, m);
                series_json(&mut out, s);
            }
            out.push_str("]}");
        }
        out.push_str("]}");
    }
    out.push(']');
    out
}

/// The page as one HTML file.
pub fn page(p: &Page) -> String {
    let mut h = String::with_capacity(256 * 1024);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{title}</title>\n<style>{UPLOT_CSS}\n{STYLE}</style>\n</head>\n<body>\n\
         <h1>{title}</h1>\n<p>{intro}</p>\n",
        title = escape(&p.title),
        intro = escape(&p.intro),
    );
    if !p.links.is_empty() {
        h.push_str("<p class=\"links\">");
        for (i, (text, href)) in p.links.iter().enumerate() {
            if i > 0 {
                h.push_str(" · ");
            }
            let _ = write!(h, "<a href=\"{}\">{}</a>", escape(href), escape(text));
        }
        h.push_str("</p>\n");
    }
    if let Some(md) = &p.markdown {
        h.push_str(&markdown_html(md));
    }
    for (i, t) in p.tables.iter().enumerate() {
        let _ = write!(
            h,
            "<h2>{}</h2>\n<table class=\"sortable\" id=\"table-{i}\">\n<thead><tr>",
            escape(&t.title)
        );
        for c in &t.header {
            let _ = write!(h, "<th>{}</th>", escape(c));
        }
        h.push_str("</tr></thead>\n<tbody>\n");
        for row in &t.rows {
            h.push_str("<tr>");
            for c in row {
                let _ = write!(h, "<td>{}</td>", escape(c));
            }
            h.push_str("</tr>\n");
        }
        let _ = writeln!(
            h,
            "</tbody>\n</table>\n<p class=\"note\">{}</p>",
            escape(&t.note)
        );
    }
    if let Some(view) = &p.view {
        h.push_str(&super::view3d::html(view));
    }
    if !p.figures.is_empty() {
        h.push_str(
            "<h2>Figures</h2>\n<p class=\"note\">Drag to zoom (every panel follows), \
             double-click to reset; the legend gives each value under the cursor. \
             Show or hide a line in every panel:</p>\n<div id=\"toggles\"></div>\n\
             <div id=\"figures\"></div>\n",
        );
    }
    if let Some((title, text)) = &p.source {
        let _ = writeln!(
            h,
            "<h2>{}</h2>\n<pre class=\"source\">{}</pre>",
            escape(title),
            escape(text)
        );
    }
    // One toggle per controller: its lines in every figure ("USDE", "USDE eps_hat", ...).
    let groups: Vec<String> = usde_core::compose::Kind::ALL
        .iter()
        .map(|k| json_str(k.label()))
        .collect();
    let _ = write!(
        h,
        "<script type=\"application/octet-stream\" id=\"figure-data\">{}</script>\n\
         <script>const GROUPS = [{}];</script>\n\
         <script>{UPLOT_JS}</script>\n<script>{SCRIPT}</script>\n<script>{}</script>\n\
         </body>\n</html>\n",
        gzip_base64(figures_json(p.figures).as_bytes()),
        groups.join(","),
        if p.view.is_some() {
            super::view3d::SCRIPT
        } else {
            ""
        }
    );
    h
}

const STYLE: &str = "
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1200px; padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; } h3 { font-size: 1em; margin: 1.2em 0 0.3em; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; text-align: left; }
th { background: #f3f3f3; cursor: pointer; user-select: none; }
th.asc::after { content: ' \\25B2'; } th.desc::after { content: ' \\25BC'; }
.note { color: #555; font-size: 0.85em; }
.source { background: #f7f7f7; padding: 0.8em; overflow: auto; font-size: 0.8em; }
#toggles label { margin-right: 1em; font-size: 0.9em; white-space: nowrap; }
.panel { margin: 0.3em 0 1em; }
";

/// The page's behaviour: charts from the figure data, the toggles, the linked axes, the sorting.
const SCRIPT: &str = r#"
"use strict";
// The page's data travels gzip-compressed in base64; the browser inflates it.
async function gunzip(b64) {
  const bytes = Uint8Array.from(atob(b64.trim()), c => c.charCodeAt(0));
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
  return new Uint8Array(await new Response(stream).arrayBuffer());
}
const charts = [];
window.usdeCharts = charts;
let syncing = false;
const cursorSync = uPlot.sync("t");
function syncX(u, key) {
  if (key !== "x" || syncing) return;
  syncing = true;
  const { min, max } = u.scales.x;
  for (const c of charts) if (c !== u) c.setScale("x", { min, max });
  syncing = false;
}
let previousX = null;
function chart(fig, panel, el) {
  const tables = [], series = [{ label: fig.x_label }], bands = [];
  if (panel.x !== undefined) {
    const x = panel.x === "previous" ? previousX : panel.x;
    previousX = x;
    const data = [x];
    for (const s of panel.series) {
      data.push(s.y);
      series.push({ label: s.label || series[series.length - 1].label, stroke: s.color, width: 1.4, dash: s.dash || undefined,
                    spanGaps: true, points: { show: false } });
      if (s.band) {
        data.push(s.band.high, s.band.low);
        const hi = series.length, lo = series.length + 1;
        series.push({ label: s.label + " (band high)", stroke: "transparent", spanGaps: true, points: { show: false } },
                    { label: s.label + " (band low)", stroke: "transparent", spanGaps: true, points: { show: false } });
        bands.push({ series: [hi, lo], fill: s.color + "33" });
      }
    }
    return draw(fig, panel, el, series, bands, data);
  }
  previousX = null;
  for (const s of panel.series) {
    tables.push([s.x, s.y]);
    series.push({ label: s.label || series[series.length - 1].label, stroke: s.color, width: 1.4, dash: s.dash || undefined,
                  spanGaps: true, points: { show: false } });
    if (s.band) {
      tables.push([s.band.hx, s.band.high], [s.band.lx, s.band.low]);
      const hi = series.length, lo = series.length + 1;
      series.push({ label: s.label + " (band high)", stroke: "transparent", spanGaps: true, points: { show: false } },
                  { label: s.label + " (band low)", stroke: "transparent", spanGaps: true, points: { show: false } });
      bands.push({ series: [hi, lo], fill: s.color + "33" });
    }
  }
  return draw(fig, panel, el, series, bands, uPlot.join(tables));
}
function draw(fig, panel, el, series, bands, data) {
  const opts = {
    title: panel.title, width: Math.max(320, el.clientWidth), height: 260, series, bands,
    scales: { x: { time: false, distr: fig.log_x ? 3 : 1 }, y: { distr: fig.log_y ? 3 : 1 } },
    axes: [{ label: fig.x_label }, { label: panel.y_label, size: 70 }],
    cursor: { sync: { key: cursorSync.key } },
    legend: { live: true },
    hooks: { setScale: [syncX], setCursor: [u => {
      // A chart of time moves the 3-D view (if the page has one) to the cursor.
      if (window.usdeViewTime && fig.x_label.startsWith("t ") && u.cursor.idx != null) window.usdeViewTime(u.data[0][u.cursor.idx]);
    }] },
  };
  const u = new uPlot(opts, data, el);
  u.figure = fig.stem;
  charts.push(u);
  return u;
}
async function usdeReport() {
  const FIGURES = JSON.parse(new TextDecoder().decode(await gunzip(document.getElementById("figure-data").textContent)));
  window.usdeFigures = FIGURES;
  const root = document.getElementById("figures");
  const labels = new Map();
  for (const fig of FIGURES) {
    const h = document.createElement("h3");
    h.textContent = fig.title;
    root.appendChild(h);
    for (const panel of fig.panels) {
      const el = document.createElement("div");
      el.className = "panel";
      root.appendChild(el);
      const u = chart(fig, panel, el);
      u.series.forEach((s, i) => {
        if (i === 0 || / \(band (high|low)\)$/.test(s.label)) return;
        const group = GROUPS.find(g => s.label === g || s.label.startsWith(g + " ")) || s.label;
        if (!labels.has(group)) labels.set(group, []);
        labels.get(group).push([u, i]);
      });
    }
  }
  const toggles = document.getElementById("toggles");
  for (const [label, where] of labels) {
    const box = document.createElement("input");
    box.type = "checkbox";
    box.checked = true;
    box.dataset.label = label;
    box.addEventListener("change", () => {
      for (const [u, i] of where) {
        u.setSeries(i, { show: box.checked });
        const band = u.series.findIndex(s => s.label === u.series[i].label + " (band high)");
        if (band > 0) { u.setSeries(band, { show: box.checked }); u.setSeries(band + 1, { show: box.checked }); }
      }
    });
    const l = document.createElement("label");
    l.appendChild(box);
    l.appendChild(document.createTextNode(" " + label));
    if (toggles) toggles.appendChild(l);
  }
  return true;
}
window.usdeReady = usdeReport();
window.addEventListener("resize", () => {
  for (const u of charts) u.setSize({ width: Math.max(320, u.root.parentNode.clientWidth), height: 260 });
});
for (const table of document.querySelectorAll("table.sortable")) {
  table.querySelectorAll("th").forEach((th, col) => th.addEventListener("click", () => {
    const body = table.tBodies[0], rows = Array.from(body.rows);
    const asc = !th.classList.contains("asc");
    table.querySelectorAll("th").forEach(t => t.classList.remove("asc", "desc"));
    th.classList.add(asc ? "asc" : "desc");
    const key = r => { const t = r.cells[col].textContent.trim(); const x = parseFloat(t); return isNaN(x) ? t : x; };
    rows.sort((a, b) => { const x = key(a), y = key(b); const c = x < y ? -1 : x > y ? 1 : 0; return asc ? c : -c; });
    for (const r of rows) body.appendChild(r);
  }));
}
"#;
