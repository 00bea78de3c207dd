//! A failing check's evidence: its window's signals, period by period, as an SVG plot (any
//! browser opens it): the net force's fundamental and RMS beside the flex plate's k·X, the
//! applied torque's peak, RMS and mean, and the safe-state and missed ticks, the window shaded
//! and a second either side of it shown; and the same periods as a Rerun recording (`viz
//! periods`).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use bridge_runtime::periods::PeriodRecord;

use super::measure::Evidence;
use super::report::{CheckResult, esc};

const WIDTH: f64 = 900.0;
const PANEL: f64 = 180.0;
const LEFT: f64 = 70.0;
const TOP: f64 = 50.0;

/// One line of a panel: its label, colour and value per period.
type Series<'a> = (&'static str, &'static str, &'a dyn Fn(&PeriodRecord) -> f64);

/// Writes `dir/evidence/<check name>.svg`; returns its path.
pub fn write(dir: &Path, c: &CheckResult, run: &Evidence) -> Result<String> {
    let (from, to) = (c.from_s - 1.0, c.to_s + 1.0);
    let shown: Vec<&PeriodRecord> = run.periods.iter().filter(|p| p.end_s >= from && p.end_s <= to).collect();
    let (t0, t1) = (from.max(0.0), to.min(run.summary.plant.sim_time_s.max(c.to_s)));
    let x = |t: f64| LEFT + (t - t0) / (t1 - t0).max(1e-9) * (WIDTH - LEFT - 20.0);
    let mut svg = String::new();
    let height = TOP + 3.0 * (PANEL + 30.0);
    let _ = writeln!(
        svg,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{height}\" font-family=\"sans-serif\" font-size=\"12\">"
    );
    let _ = writeln!(svg, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    let title = format!("{}: {}", c.name, c.describe());
    let _ = writeln!(svg, "<text x=\"{LEFT}\" y=\"20\" font-size=\"14\">{}</text>", esc(&title));
    let _ = writeln!(
        svg,
        "<text x=\"{LEFT}\" y=\"38\">window {} s to {} s (shaded), period by period; simulated time, s</text>",
        c.from_s, c.to_s
    );
    let spring = |p: &PeriodRecord| run.spring_n_per_m * p.amplitude_mm * 1e-3;
    let panels: [(&str, Vec<Series>); 3] = [
        (
            "force, N",
            vec![
                ("k·X (plate alone)", "#999999", &spring),
                ("fundamental", "#d62728", &|p| p.force_fundamental_n),
                ("RMS", "#1f77b4", &|p| p.force_rms_n),
            ],
        ),
        (
            "torque, N·m",
            vec![
                ("peak", "#d62728", &|p| p.torque_peak_nm),
                ("RMS", "#1f77b4", &|p| p.torque_rms_nm),
                ("mean", "#2ca02c", &|p| p.torque_mean_nm),
            ],
        ),
        (
            "ticks",
            vec![
                ("safe state", "#d62728", &|p| p.safe_ticks as f64),
                ("missed", "#ff7f0e", &|p| p.missed_ticks as f64),
                ("rejected", "#9467bd", &|p| p.rejected_commands as f64),
            ],
        ),
    ];
    for (i, (label, series)) in panels.iter().enumerate() {
        let top = TOP + i as f64 * (PANEL + 30.0) + 10.0;
        panel(&mut svg, (top, label), (&x, x(c.from_s), x(c.to_s)), &shown, series);
    }
    for t in ticks(t0, t1) {
        let _ = writeln!(svg, "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{t}</text>", x(t), height - 8.0);
    }
    svg.push_str("</svg>\n");
    let path = dir.join("evidence").join(format!("{}.svg", slug(&c.name)));
    bridge_runtime::files::write_atomic(&path, svg.as_bytes())?;
    Ok(path.display().to_string())
}

/// The check's file name: its name with anything but ASCII letters and digits as `-`.
fn slug(name: &str) -> String {
    name.chars().map(|ch| if ch.is_ascii_alphanumeric() { ch } else { '-' }).collect()
}

/// `dir/evidence/<check name>.rrd`: the periods a second either side of the window as a Rerun
/// recording, by `viz periods`; its path, or why there is none.
pub fn record(dir: &Path, c: &CheckResult, spring_n_per_m: f64) -> Result<String> {
    let path = dir.join("evidence").join(format!("{}.rrd", slug(&c.name)));
    let args = bridge_runtime::cli::viz::PeriodsArgs {
        periods: dir.join(PeriodRecord::FILE),
        from_s: Some((c.from_s - 1.0).max(0.0)),
        to_s: Some(c.to_s + 1.0),
        spring_n_per_m,
        sink: bridge_runtime::cli::viz::SinkArgs {
            save: Some(path.clone()),
            ..bridge_runtime::cli::viz::SinkArgs::default()
        },
    };
    let log = dir.join("evidence").join(format!("{}.log", slug(&c.name)));
    let mut viz = crate::launch::Proc::spawn("viz", &crate::launch::binary("viz")?, &args.to_args()?, &log)?;
    match viz.wait_timeout(std::time::Duration::from_secs(60))? {
        Some(s) if s.success() => Ok(path.display().to_string()),
        _ => {
            viz.stop(std::time::Duration::from_secs(1)).ok();
            anyhow::bail!("viz periods failed; see {}", log.display())
        }
    }
}

/// One panel: its frame and label, the window shaded, a polyline per series with its legend.
fn panel(
    svg: &mut String,
    (top, label): (f64, &str),
    (x, w0, w1): (&dyn Fn(f64) -> f64, f64, f64),
    shown: &[&PeriodRecord],
    series: &[Series],
) {
    let values = shown.iter().flat_map(|p| series.iter().map(move |(_, _, f)| f(p)));
    let (lo, hi) = values.filter(|v| v.is_finite()).fold((0.0f64, 0.0f64), |(l, h), v| (l.min(v), h.max(v)));
    let hi = if hi > lo { hi } else { lo + 1.0 };
    let y = |v: f64| top + PANEL - (v - lo) / (hi - lo) * PANEL;
    let right = WIDTH - 20.0;
    let _ =
        writeln!(svg, "<rect x=\"{w0:.1}\" y=\"{top}\" width=\"{:.1}\" height=\"{PANEL}\" fill=\"#fff3c4\"/>", w1 - w0);
    let _ = writeln!(
        svg,
        "<rect x=\"{LEFT}\" y=\"{top}\" width=\"{:.1}\" height=\"{PANEL}\" fill=\"none\" stroke=\"black\"/>",
        right - LEFT
    );
    let _ = writeln!(svg, "<text x=\"4\" y=\"{:.1}\">{}</text>", top + 12.0, esc(label));
    let _ = writeln!(svg, "<text x=\"4\" y=\"{:.1}\">{}</text>", top + 28.0, num(hi));
    let _ = writeln!(svg, "<text x=\"4\" y=\"{:.1}\">{}</text>", top + PANEL, num(lo));
    for (j, (name, colour, f)) in series.iter().enumerate() {
        let points: Vec<String> = shown.iter().map(|p| format!("{:.1},{:.1}", x(p.end_s), y(f(p)))).collect();
        let _ = writeln!(
            svg,
            "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.5\" points=\"{}\"/>",
            points.join(" ")
        );
        let lx = LEFT + 10.0 + j as f64 * 170.0;
        let _ = writeln!(svg, "<text x=\"{lx:.1}\" y=\"{:.1}\" fill=\"{colour}\">{}</text>", top - 2.0, esc(name));
    }
}

/// Round times along the axis.
fn ticks(t0: f64, t1: f64) -> Vec<f64> {
    let span = (t1 - t0).max(1e-6);
    let step =
        [0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0].into_iter().find(|s| span / s <= 10.0).unwrap_or(200.0);
    let first = (t0 / step).ceil() as i64;
    (first..).map(|i| i as f64 * step).take_while(|t| *t <= t1 + 1e-9).take(20).collect()
}

fn num(v: f64) -> String {
    format!("{v:.3}")
}
