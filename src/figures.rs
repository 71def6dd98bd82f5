//! The paper's figures regenerated as SVG from the twelve runs of `rafsmc reproduce`.
//!
//! | file | paper |
//! |---|---|
//! | `desired_trajectories.svg` | Figs. 20, 24 |
//! | `pick_and_place_positions.svg` | Fig. 25 |
//! | `tracking_error_<experiment>.svg` | Figs. 21–23 (one panel per joint, all six laws) |
//! | `torques_<experiment>.svg` | chattering of SMC against the smooth adaptive laws |
//! | `gain_slope_<experiment>.svg` | Figs. 10, 16 (K(t), Λ(t)) |
//! | `link3_change.svg` | Fig. 19 |
//! | `fuzzy_surfaces.svg` | Figs. 4, 9, 15 |
//! | `iae_ratios.svg` | Tables 2–3 as IAE ratios to SMC, ours beside the paper's |
use std::path::{Path, PathBuf};

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use rafsmc_core::fuzzy::{PaperSystem, SlopeRule};
use rafsmc_core::sim::Trajectory;
use rafsmc_core::Experiment;

use crate::paper;
use crate::reproduce::RunReport;
use crate::Error;

/// Display names of the six laws, in paper order.
pub const LABELS: [&str; 6] = ["SMC", "FSMC", "RASMC", "RAFSMC-K", "RAFSMC-λ", "RAFSMC-Kλ"];

const LAW_COLORS: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
    RGBColor(148, 103, 189),
    RGBColor(0, 0, 0),
];
const JOINT_COLORS: [RGBColor; 3] = [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44)];
const FONT: &str = "sans-serif";
/// At most this many points per drawn series (SVG size); the runs are logged at 1 ms.
const MAX_POINTS: usize = 3000;

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn plot_err(path: &Path) -> impl Fn(String) -> Error + '_ {
    move |message| Error::Figure { path: path.display().to_string(), message }
}

/// Range of all values with a 5 % margin (and a minimum width).
fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * hi.abs().max(1.0)).max(1e-12);
    (lo - pad, hi + pad)
}

/// A tick label: plain decimals where they read well, scientific otherwise, and a clean zero.
fn tick(v: f64) -> String {
    let a = v.abs();
    if a < 1e-12 {
        "0".into()
    } else if (1e-2..1e5).contains(&a) {
        format!("{v:.3}")
    } else {
        format!("{v:.2e}")
    }
}

/// One line series: label, colour, points.
struct Series {
    label: String,
    color: RGBColor,
    points: Vec<(f64, f64)>,
}

fn decimated(t: &[f64], v: impl Fn(usize) -> f64) -> Vec<(f64, f64)> {
    let step = t.len().div_ceil(MAX_POINTS).max(1);
    (0..t.len()).step_by(step).map(|i| (t[i], v(i))).collect()
}

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The legend box every panel uses (upper right).
fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 11))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

/// Draws line series on one panel with labelled axes and a legend.
fn panel(area: &Area, title: &str, x_desc: &str, y_desc: &str, series: &[Series]) -> Result<(), String> {
    let (x0, x1) = span(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let (y0, y1) = span(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 16))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 12))
        .y_label_formatter(&|v| tick(*v))
        .draw()
        .map_err(|e| e.to_string())?;
    for s in series {
        let color = s.color;
        chart
            .draw_series(LineSeries::new(s.points.iter().copied(), color.stroke_width(1)))
            .map_err(|e| e.to_string())?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
    }
    legend(&mut chart)
}

/// One series per law in `laws` (indices into the experiment's six runs) of `value(trajectory, sample)`.
fn law_series(
    runs: &[RunReport],
    laws: &[usize],
    value: impl Fn(&Trajectory, usize) -> f64,
) -> Result<Vec<Series>, String> {
    laws.iter()
        .map(|&c| {
            let tr = traj(&runs[c]).map_err(|e| e.to_string())?;
            Ok(Series {
                label: LABELS[c].into(),
                color: LAW_COLORS[c],
                points: decimated(&tr.t, |i| value(tr, i)),
            })
        })
        .collect()
}

const ALL_LAWS: [usize; 6] = [0, 1, 2, 3, 4, 5];

/// Half-width of the torque window around the onset `[s]`.
const ZOOM: f64 = 0.02;

/// Re-runs `laws` of an experiment up to `ZOOM` past the onset, logging every control period, and
/// keeps the samples within `ZOOM` of the onset.
fn zoom_runs(runs: &[RunReport], laws: &[usize]) -> Result<Vec<RunReport>, Error> {
    let mut out = Vec::with_capacity(laws.len());
    for &c in laws {
        let mut s = runs[c].scenario.clone();
        let onset = s.uncertainty.onset.time;
        s.sim.log_every = 1;
        s.sim.duration = (onset + ZOOM).min(s.sim.duration).max(s.sim.dt);
        let r = s.build()?.run();
        let mut tr = Trajectory::default();
        let keep: Vec<usize> =
            (0..r.trajectory.len()).filter(|&i| r.trajectory.t[i] >= onset - ZOOM).collect();
        for &i in &keep {
            let t = &r.trajectory;
            tr.t.push(t.t[i]);
            tr.q.push(t.q[i]);
            tr.qd.push(t.qd[i]);
            tr.q_ref.push(t.q_ref[i]);
            tr.qd_ref.push(t.qd_ref[i]);
            tr.e.push(t.e[i]);
            tr.s.push(t.s[i]);
            tr.u.push(t.u[i]);
            tr.k.push(t.k[i]);
            tr.lam.push(t.lam[i]);
            tr.d_est.push(t.d_est[i]);
        }
        out.push(RunReport {
            scenario: s,
            metrics: r.metrics,
            outcome: r.outcome,
            wall_s: 0.0,
            trajectory: Some(tr),
        });
    }
    Ok(out)
}

fn traj(run: &RunReport) -> Result<&Trajectory, Error> {
    run.trajectory.as_ref().ok_or_else(|| Error::Figure {
        path: "figures".into(),
        message: "figures need the runs' trajectories (record them)".into(),
    })
}

fn svg<F>(dir: &Path, name: &str, size: (u32, u32), draw: F) -> Result<PathBuf, Error>
where
    F: FnOnce(&Area) -> Result<(), String>,
{
    let path = dir.join(name);
    {
        let root = SVGBackend::new(&path, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(&path)(e.to_string()))?;
        draw(&root).map_err(plot_err(&path))?;
        root.present().map_err(|e| plot_err(&path)(e.to_string()))?;
    }
    Ok(path)
}

/// Writes every figure into `dir` from the twelve default runs (tracking then pick-and-place,
/// controllers in paper order, trajectories recorded). Returns the files written.
pub fn write_all(dir: &Path, runs: &[RunReport]) -> Result<Vec<PathBuf>, Error> {
    if runs.len() != 12 {
        return Err(Error::Figure {
            path: dir.display().to_string(),
            message: format!("figures need the 12 paper runs, got {}", runs.len()),
        });
    }
    std::fs::create_dir_all(dir).map_err(|source| Error::Io { path: dir.display().to_string(), source })?;
    let mut files = Vec::new();
    let by_exp = |e: usize| &runs[e * 6..e * 6 + 6];

    // Desired trajectories (Figs. 20, 24).
    files.push(svg(dir, "desired_trajectories.svg", (1000, 420), |root| {
        let areas = root.split_evenly((1, 2));
        for (e, area) in areas.iter().enumerate() {
            let tr = traj(&by_exp(e)[0]).map_err(|e| e.to_string())?;
            let s = Series {
                label: "qd (every joint)".into(),
                color: BLACK,
                points: decimated(&tr.t, |i| tr.q_ref[i][0]),
            };
            let title =
                ["Desired trajectory, tracking: 1 − cos(πt)", "Desired trajectory, pick-and-place"][e];
            panel(area, title, "t [s]", "qd [rad]", &[s])?;
        }
        Ok(())
    })?);

    // Pick-and-place joint positions (Fig. 25).
    files.push(svg(dir, "pick_and_place_positions.svg", (1000, 900), |root| {
        let runs = by_exp(1);
        for (j, area) in root.split_evenly((3, 1)).iter().enumerate() {
            let r = traj(&runs[0]).map_err(|e| e.to_string())?;
            let mut series = vec![Series {
                label: "reference".into(),
                color: RGBColor(128, 128, 128),
                points: decimated(&r.t, |i| r.q_ref[i][j]),
            }];
            series.extend(law_series(runs, &ALL_LAWS, |tr, i| tr.q[i][j])?);
            panel(
                area,
                &format!("Pick-and-place, joint {} position", j + 1),
                "t [s]",
                &format!("q{} [rad]", j + 1),
                &series,
            )?;
        }
        Ok(())
    })?);

    for (e, exp) in Experiment::ALL.iter().enumerate() {
        let runs = by_exp(e);
        let name = exp.name();
        // Tracking error of each joint, all six laws (Figs. 21–23).
        files.push(svg(dir, &format!("tracking_error_{name}.svg"), (1000, 900), |root| {
            for (j, area) in root.split_evenly((3, 1)).iter().enumerate() {
                let series = law_series(runs, &ALL_LAWS, |tr, i| tr.e[i][j])?;
                panel(
                    area,
                    &format!("{name}: tracking error, joint {}", j + 1),
                    "t [s]",
                    &format!("e{} [rad]", j + 1),
                    &series,
                )?;
            }
            Ok(())
        })?);
        // Torques: the chattering of SMC and FSMC against RAFSMC-Kλ. Chattering lives at the
        // control rate (every 20 µs), so a 1 ms log would alias it: these three laws are re-run to
        // just past the onset and drawn at every control period in a window around it.
        let zoom = zoom_runs(runs, &[0, 1, 5])?;
        files.push(svg(dir, &format!("torques_{name}.svg"), (1000, 900), |root| {
            for (j, area) in root.split_evenly((3, 1)).iter().enumerate() {
                let series = law_series(&zoom, &[0, 1, 2], |tr, i| tr.u[i][j])?;
                let series: Vec<Series> = series
                    .into_iter()
                    .zip([0, 1, 5])
                    .map(|(mut s, c)| {
                        s.label = LABELS[c].into();
                        s.color = LAW_COLORS[c];
                        s
                    })
                    .collect();
                panel(
                    area,
                    &format!(
                        "{name}: control torque, joint {}, every control period around the onset",
                        j + 1
                    ),
                    "t [s]",
                    &format!("u{} [N·m]", j + 1),
                    &series,
                )?;
            }
            Ok(())
        })?);
        // K(t) and Λ(t) of the self-tuned laws (Figs. 10, 16).
        files.push(svg(dir, &format!("gain_slope_{name}.svg"), (1200, 800), |root| {
            let areas = root.split_evenly((2, 3));
            for (j, area) in areas.iter().enumerate() {
                let (joint, gain) = (j % 3, j < 3);
                let laws: [usize; 2] = if gain { [3, 5] } else { [4, 5] };
                let series =
                    law_series(runs, &laws, |tr, i| if gain { tr.k[i][joint] } else { tr.lam[i][joint] })?;
                let (what, unit) = if gain { ("K", "K [1/s]") } else { ("Λ", "λ [1/s]") };
                panel(area, &format!("{name}: {what}(t), joint {}", joint + 1), "t [s]", unit, &series)?;
            }
            Ok(())
        })?);
    }

    // The link-3 change (Fig. 19), from the tracking scenario.
    files.push(svg(dir, "link3_change.svg", (1000, 700), |root| {
        let sc = &runs[0].scenario;
        let tr = traj(&runs[0]).map_err(|e| e.to_string())?;
        let onset = sc.uncertainty.onset.time;
        let change = &sc.uncertainty.link3_change;
        let before = [sc.arm.link_mass[2], sc.arm.link_inertia[2], sc.arm.com_distance[2]];
        let after =
            if change.enabled { [change.to.mass, change.to.inertia, change.to.com_distance] } else { before };
        let names = [("mass ml3", "ml3 [kg]"), ("inertia Il3", "Il3 [kg·m²]"), ("COM distance l3", "l3 [m]")];
        for (k, area) in root.split_evenly((3, 1)).iter().enumerate() {
            let points =
                decimated(&tr.t, |i| if tr.t[i] >= onset - 0.5 * sc.sim.dt { after[k] } else { before[k] });
            let s = Series { label: format!("link 3 {}", names[k].0), color: JOINT_COLORS[k], points };
            panel(
                area,
                &format!("Link 3 {} (change at t = {onset} s)", names[k].0),
                "t [s]",
                names[k].1,
                &[s],
            )?;
        }
        Ok(())
    })?);

    // Fuzzy control surfaces (Figs. 4, 9, 15).
    files.push(svg(dir, "fuzzy_surfaces.svg", (1500, 520), |root| {
        let systems = [
            ("FSMC (Table 1): uf", "s / Ns", "ṡ / Nṡ", PaperSystem::fsmc()),
            (
                "K supervisor: K [1/s]",
                "e [rad]",
                "ė [rad/s]",
                PaperSystem::gain_tuner(5000.0, 15000.0).map_err(|e| e.to_string())?,
            ),
            (
                "Λ supervisor (shrink): λ [1/s]",
                "e [rad]",
                "ė [rad/s]",
                PaperSystem::slope_tuner(0.5, 5.0, SlopeRule::Shrink).map_err(|e| e.to_string())?,
            ),
        ];
        for (area, (title, xd, yd, f)) in root.split_evenly((1, 3)).iter().zip(systems) {
            heatmap(area, title, xd, yd, &f)?;
        }
        Ok(())
    })?);

    // IAE ratios to SMC, ours beside the paper's.
    files.push(svg(dir, "iae_ratios.svg", (1100, 450), |root| {
        for (e, area) in root.split_evenly((1, 2)).iter().enumerate() {
            let runs = by_exp(e);
            let total = |c: usize| runs[c].metrics.iae.iter().sum::<f64>();
            let ours: Vec<f64> = (0..6).map(|c| total(c) / total(0)).collect();
            let table = paper::table(Experiment::ALL[e]);
            let ptotal = |c: usize| table.iae[c].iter().sum::<f64>();
            let theirs: Vec<f64> = (0..6).map(|c| ptotal(c) / ptotal(0)).collect();
            bars(area, &format!("{}: total IAE / SMC", Experiment::ALL[e].name()), &ours, &theirs)?;
        }
        Ok(())
    })?);
    Ok(files)
}

/// A heat map of `f` over its input ranges, with a colour bar.
fn heatmap(area: &Area, title: &str, x_desc: &str, y_desc: &str, f: &PaperSystem) -> Result<(), String> {
    const N: usize = 41;
    let (a, b, y) = f.surface(N, N).map_err(|e| e.to_string())?;
    let (lo, hi) = (f.output().min(), f.output().max());
    let (plot, bar) = area.split_horizontally(area.dim_in_pixel().0 - 70);
    let dx = (a[1] - a[0]) / 2.0;
    let dy = (b[1] - b[0]) / 2.0;
    let mut chart = ChartBuilder::on(&plot)
        .caption(title, (FONT, 15))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(55)
        .build_cartesian_2d(a[0] - dx..a[N - 1] + dx, b[0] - dy..b[N - 1] + dy)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 11))
        .draw()
        .map_err(|e| e.to_string())?;
    let cells = (0..N).flat_map(|j| (0..N).map(move |i| (i, j)));
    chart
        .draw_series(cells.map(|(i, j)| {
            let c = colormap((y[j * N + i] - lo) / (hi - lo));
            Rectangle::new([(a[i] - dx, b[j] - dy), (a[i] + dx, b[j] + dy)], c.filled())
        }))
        .map_err(|e| e.to_string())?;
    // Colour bar with its value scale.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(30)
        .margin_bottom(40)
        .y_label_area_size(45)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(|e| e.to_string())?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style((FONT, 10))
        .draw()
        .map_err(|e| e.to_string())?;
    let steps = 64;
    cb.draw_series((0..steps).map(|k| {
        let v0 = lo + (hi - lo) * k as f64 / steps as f64;
        let v1 = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, v0), (1.0, v1)], colormap((k as f64 + 0.5) / steps as f64).filled())
    }))
    .map_err(|e| e.to_string())?;
    Ok(())
}

/// Blue → white → red for `v ∈ [0, 1]`.
fn colormap(v: f64) -> RGBColor {
    let v = v.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64, t: f64| (a + (b - a) * t).round() as u8;
    if v < 0.5 {
        let t = v / 0.5;
        RGBColor(lerp(33.0, 247.0, t), lerp(102.0, 247.0, t), lerp(172.0, 247.0, t))
    } else {
        let t = (v - 0.5) / 0.5;
        RGBColor(lerp(247.0, 178.0, t), lerp(247.0, 24.0, t), lerp(247.0, 43.0, t))
    }
}

/// Grouped bars: ours and the paper's ratio per controller.
fn bars(area: &Area, title: &str, ours: &[f64], theirs: &[f64]) -> Result<(), String> {
    let top = ours.iter().chain(theirs).cloned().fold(0.0, f64::max) * 1.15;
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 15))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-0.5..5.5, 0.0..top.max(1.1))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(6)
        .x_label_formatter(&|x: &f64| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && (0.0..6.0).contains(&i) {
                LABELS[i as usize].to_string()
            } else {
                String::new()
            }
        })
        .y_desc("IAE ratio to SMC [-]")
        .label_style((FONT, 11))
        .draw()
        .map_err(|e| e.to_string())?;
    let (ours_color, paper_color) = (RGBColor(31, 119, 180), RGBColor(190, 190, 190));
    chart
        .draw_series(ours.iter().enumerate().map(|(i, &v)| {
            Rectangle::new([(i as f64 - 0.38, 0.0), (i as f64 - 0.02, v)], ours_color.filled())
        }))
        .map_err(|e| e.to_string())?
        .label("ours (∫|e|dt)")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], ours_color.filled()));
    chart
        .draw_series(theirs.iter().enumerate().map(|(i, &v)| {
            Rectangle::new([(i as f64 + 0.02, 0.0), (i as f64 + 0.38, v)], paper_color.filled())
        }))
        .map_err(|e| e.to_string())?
        .label("paper (Tables 2–3)")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], paper_color.filled()));
    legend(&mut chart)
}
