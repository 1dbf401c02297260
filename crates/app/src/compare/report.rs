//! The study's report: the error-against-time plot (SVG) and the HTML page.

use super::REL_MSE_EPSILON;
use super::jobs::{Job, Record};
use mediancut_core::partition::Method;
use mediancut_gpu::Mode;

/// The series a job belongs to (a line of the plot, a row of the grid),
/// and what varies along it (its point's label, its column).
fn series_of(job: &Job) -> (String, String) {
    match job.mode() {
        Mode::MedianCut => (
            format!(
                "median cut: {} partition, {}, {} lights per sample{}",
                job.method().map_or("", |m| m.name()),
                job.placement().map_or("", |p| p.name()),
                job.lights_per_sample().map_or("", |l| l.name()),
                if job.specular_from_map() {
                    ", specular from the map"
                } else {
                    ""
                }
            ),
            format!("n={}", job.lights().unwrap_or(0)),
        ),
        Mode::Environment if job.mis() => ("environment (MIS)".into(), format!("{} spp", job.spp)),
        Mode::Environment => ("environment".into(), format!("{} spp", job.spp)),
        Mode::Engine => ("engine rig".into(), format!("{} spp", job.spp)),
        Mode::Stratified => (
            format!(
                "stratified{}{}: {} partition, {} regions",
                if job.mis() { " (MIS)" } else { "" },
                if job.control_variate() {
                    ""
                } else {
                    " without control variate"
                },
                job.method().map_or("", |m| m.name()),
                job.lights().unwrap_or(0)
            ),
            format!("{} spp", job.spp),
        ),
    }
}

/// Error (RMSE) against render time, log-log, one series per lighting,
/// each point labelled with its light count or samples.
pub fn plot_svg(records: &[Record]) -> String {
    let (w, h, margin) = (760.0f64, 440.0f64, 60.0f64);
    let points: Vec<(String, f64, f64, String)> = records
        .iter()
        .filter(|r| r.2.rmse > 0.0)
        .map(|(job, rec, e, _)| {
            let (series, label) = series_of(job);
            (
                series,
                (rec.preprocess_ms + rec.render_ms).max(1e-3),
                e.rmse,
                label,
            )
        })
        .collect();
    let mut series: Vec<String> = points.iter().map(|p| p.0.clone()).collect();
    series.sort();
    series.dedup();
    // The legend below the axes, one line a series, so that long names
    // neither run off the picture nor cover the points.
    let total_h = h + 18.0 * series.len() as f64 + 10.0;
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{total_h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    if points.is_empty() {
        svg.push_str("<text x=\"20\" y=\"30\">no errors to plot</text></svg>\n");
        return svg;
    }
    let lx = |v: f64| v.log10();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (_, t, e, _) in &points {
        x0 = x0.min(lx(*t));
        x1 = x1.max(lx(*t));
        y0 = y0.min(lx(*e));
        y1 = y1.max(lx(*e));
    }
    let (x0, x1) = (x0.floor(), x1.ceil().max(x0.floor() + 1.0));
    let (y0, y1) = (y0.floor(), y1.ceil().max(y0.floor() + 1.0));
    let px = |t: f64| margin + (lx(t) - x0) / (x1 - x0) * (w - 2.0 * margin);
    let py = |e: f64| h - margin - (lx(e) - y0) / (y1 - y0) * (h - 2.0 * margin);
    svg.push_str(&format!(
        "<line x1=\"{m}\" y1=\"{b}\" x2=\"{r}\" y2=\"{b}\" stroke=\"black\"/>\n<line x1=\"{m}\" y1=\"{m}\" x2=\"{m}\" y2=\"{b}\" stroke=\"black\"/>\n",
        m = margin,
        b = h - margin,
        r = w - margin
    ));
    for d in x0 as i32..=x1 as i32 {
        let x = margin + (d as f64 - x0) / (x1 - x0) * (w - 2.0 * margin);
        svg.push_str(&format!(
            "<text x=\"{x}\" y=\"{}\" text-anchor=\"middle\">10^{d}</text>\n",
            h - margin + 18.0
        ));
    }
    for d in y0 as i32..=y1 as i32 {
        let y = h - margin - (d as f64 - y0) / (y1 - y0) * (h - 2.0 * margin);
        svg.push_str(&format!(
            "<text x=\"{}\" y=\"{y}\" text-anchor=\"end\">10^{d}</text>\n",
            margin - 6.0
        ));
    }
    svg.push_str(&format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">time per image, ms (preprocessing + render)</text>\n<text x=\"14\" y=\"{}\" transform=\"rotate(-90 14 {})\" text-anchor=\"middle\">RMSE vs reference</text>\n",
        w / 2.0,
        h - 14.0,
        h / 2.0,
        h / 2.0
    ));
    let colors = [
        "#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
    ];
    for (i, name) in series.iter().enumerate() {
        let color = colors[i % colors.len()];
        let mut pts: Vec<&(String, f64, f64, String)> =
            points.iter().filter(|p| &p.0 == name).collect();
        pts.sort_by(|a, b| a.1.total_cmp(&b.1));
        let line: Vec<String> = pts
            .iter()
            .map(|p| format!("{:.1},{:.1}", px(p.1), py(p.2)))
            .collect();
        svg.push_str(&format!(
            "<polyline fill=\"none\" stroke=\"{color}\" stroke-width=\"2\" points=\"{}\"/>\n",
            line.join(" ")
        ));
        for p in &pts {
            svg.push_str(&format!(
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"4\" fill=\"{color}\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\" fill=\"{color}\">{}</text>\n",
                px(p.1),
                py(p.2),
                px(p.1) + 6.0,
                py(p.2) - 6.0,
                html_escape(&p.3)
            ));
        }
        svg.push_str(&format!(
            "<rect x=\"{}\" y=\"{}\" width=\"12\" height=\"12\" fill=\"{color}\"/><text x=\"{}\" y=\"{}\">{}</text>\n",
            margin,
            h + 18.0 * i as f64 - 4.0,
            margin + 18.0,
            h + 18.0 * i as f64 + 6.0,
            html_escape(name)
        ));
    }
    svg.push_str("</svg>\n");
    svg
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

pub fn report_html(
    summary: &serde_json::Value,
    records: &[Record],
    figures: &[(Method, usize, String)],
) -> String {
    let mut html = String::from(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>mediancut comparison</title>\n<style>body{font-family:sans-serif;margin:2em;max-width:1400px}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:4px 8px;text-align:right}th{background:#eee}td.l{text-align:left}.grid{display:flex;flex-wrap:wrap;gap:12px}.cell{text-align:center;font-size:13px}img{image-rendering:pixelated}table.figure th{text-align:left;vertical-align:middle;max-width:14em;background:none;border:none}table.figure td{border:none}</style></head><body>\n",
    );
    html.push_str("<h1>Median cut against environment lighting</h1>\n");
    html.push_str(&format!(
        "<p>Scene <b>{}</b>, map <b>{}</b>, {}x{} pixels, adapter {}. Reference: environment lighting at {} spp (<a href=\"ref.exr\">ref.exr</a>). Errors on linear radiance against the reference; relative MSE uses &epsilon; = {}; MAE is on the tone-mapped 8-bit images. &ldquo;Objects&rdquo; columns count only the pixels the objects fully cover, without the anti-aliased outline and the background. The reference's own noise (from its two independent halves), below which no error can go: RMSE {}, objects {}.</p>\n",
        html_escape(summary["scene"].as_str().unwrap_or("")),
        html_escape(summary["map"].as_str().unwrap_or("")),
        summary["width"],
        summary["height"],
        html_escape(summary["adapter"].as_str().unwrap_or("")),
        summary["reference"]["spp"],
        REL_MSE_EPSILON,
        number(&summary["reference"]["noise_rmse"]),
        number(&summary["reference"]["noise_rmse_objects"]),
    ));
    html.push_str("<h2>Timings and errors</h2>\n<table><tr><th>configuration</th><th>lighting</th><th>partition</th><th>placement</th><th>lights</th><th>spp</th><th>preprocess ms</th><th>render ms</th><th>total ms</th><th>rays</th><th>RMSE</th><th>RMSE (objects)</th><th>rel. MSE</th><th>rel. MSE (objects)</th><th>MAE (tone-mapped)</th></tr>\n");
    for (job, r, e, _) in records {
        html.push_str(&format!(
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{:.1}</td><td>{:.0}</td><td>{:.0}</td><td>{}</td><td>{:.5}</td><td>{}</td><td>{:.5}</td><td>{}</td><td>{:.5}</td></tr>\n",
            job.id,
            job.mode().name(),
            job.method().map_or("", |m| m.name()),
            job.placement().map_or("", |p| p.name()),
            job.lights().map_or(String::new(), |n| n.to_string()),
            job.spp,
            r.preprocess_ms,
            r.render_ms,
            r.preprocess_ms + r.render_ms,
            r.primary_rays + r.shadow_rays,
            e.rmse,
            e.rmse_objects.map_or("-".into(), |v| format!("{v:.5}")),
            e.rel_mse,
            e.rel_mse_objects.map_or("-".into(), |v| format!("{v:.5}")),
            e.mae_tonemapped
        ));
    }
    html.push_str("</table>\n<h2>Error against time</h2>\n<p>The equal-time comparison: each point is one configuration.</p>\n<img src=\"error-vs-time.svg\" alt=\"RMSE against time\">\n");
    // The images as a paper figure: one row per series, one column per
    // light count or sample count, each image above its error map.
    html.push_str("<h2>Images</h2>\n<table class=\"figure\"><tr><th>reference</th><td class=\"cell\"><img src=\"ref.png\" width=\"240\"></td></tr>\n");
    let mut rows: Vec<String> = records.iter().map(|r| series_of(&r.0).0).collect();
    rows.dedup();
    let mut seen = Vec::new();
    rows.retain(|r| {
        let new = !seen.contains(r);
        seen.push(r.clone());
        new
    });
    for row in &rows {
        html.push_str(&format!("<tr><th>{}</th>", html_escape(row)));
        for (job, _, e, _) in records.iter().filter(|r| &series_of(&r.0).0 == row) {
            html.push_str(&format!(
                "<td class=\"cell\"><img src=\"runs/{id}.png\" width=\"240\"><br><img src=\"runs/{id}-error.png\" width=\"240\"><br>{}<br>RMSE {:.4}{}</td>",
                html_escape(&series_of(job).1),
                e.rmse,
                e.rmse_objects.map_or(String::new(), |v| format!(", objects {v:.4}")),
                id = job.id
            ));
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</table>\n<p>Error maps: relative luminance error on the pixels the objects fully cover, black (none) through red and yellow to white (100 %); the background and the outline are dark.</p>\n<h2>Regions and lights</h2>\n<div class=\"grid\">\n");
    for (method, n, path) in figures {
        html.push_str(&format!(
            "<div class=\"cell\"><img src=\"{path}\" width=\"400\"><br>{}, {n} regions</div>\n",
            method.name()
        ));
    }
    html.push_str("</div>\n</body></html>\n");
    html
}

/// A number of the summary, or a dash when unknown.
fn number(v: &serde_json::Value) -> String {
    v.as_f64().map_or("-".into(), |x| format!("{x:.5}"))
}
