//! The paper's figures (root `figures`): every SVG parses and holds the series it promises.
use rafsmc::core::{ControllerConfig, Experiment, Scenario};
use rafsmc::figures::{self, LABELS};
use rafsmc::reproduce::run_all;

/// Polylines with more than 20 points: the data series (axes and ticks are short).
fn data_series(doc: &roxmltree::Document) -> usize {
    doc.descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .filter(|n| n.attribute("points").is_some_and(|p| p.split_whitespace().count() > 20))
        .count()
}

fn texts(doc: &roxmltree::Document) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .map(str::to_string)
        .collect()
}

#[test]
fn every_figure_renders_with_its_series_axes_and_legends() {
    // Short runs of the twelve paper scenarios (onset moved inside them).
    let scenarios: Vec<Scenario> = Experiment::ALL
        .iter()
        .flat_map(|e| ControllerConfig::PAPER_IDS.iter().map(move |c| (e, c)))
        .map(|(e, c)| {
            let mut s = Scenario::paper(e.name(), c).unwrap();
            s.sim.duration = 0.6;
            s.uncertainty.onset.time = 0.3;
            s
        })
        .collect();
    let runs = run_all(&scenarios, true, None, None, &|_, _| ()).unwrap();
    let dir = std::env::temp_dir().join(format!("rafsmc-fig-{}", std::process::id()));
    let files = figures::write_all(&dir, &runs).unwrap();
    let expect: [(&str, usize, &[&str]); 11] = [
        ("desired_trajectories.svg", 2, &["qd [rad]", "t [s]"]),
        ("pick_and_place_positions.svg", 21, &["q1 [rad]", "reference", "SMC", "RAFSMC-Kλ"]),
        ("tracking_error_tracking.svg", 18, &["e1 [rad]", "e3 [rad]", "FSMC", "RAFSMC-λ"]),
        ("torques_tracking.svg", 9, &["u2 [N·m]", "SMC", "FSMC", "RAFSMC-Kλ"]),
        ("gain_slope_tracking.svg", 12, &["K [1/s]", "λ [1/s]", "RAFSMC-K", "RAFSMC-λ"]),
        ("tracking_error_pick-and-place.svg", 18, &["e2 [rad]", "RASMC"]),
        ("torques_pick-and-place.svg", 9, &["u1 [N·m]"]),
        ("gain_slope_pick-and-place.svg", 12, &["K [1/s]"]),
        ("link3_change.svg", 3, &["ml3 [kg]", "Il3 [kg·m²]", "l3 [m]"]),
        ("fuzzy_surfaces.svg", 0, &["s / Ns", "e [rad]", "ė [rad/s]"]),
        ("iae_ratios.svg", 0, &["IAE ratio to SMC [-]", "ours (∫|e|dt)", "paper (Tables 2–3)", "RAFSMC-Kλ"]),
    ];
    assert_eq!(files.len(), expect.len());
    for (name, series, labels) in expect {
        let path = dir.join(name);
        assert!(files.contains(&path), "{name} not written");
        let text = std::fs::read_to_string(&path).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        assert_eq!(data_series(&doc), series, "{name}: data series");
        let t = texts(&doc);
        for l in labels {
            assert!(t.iter().any(|x| x.contains(l)), "{name}: no text {l:?}");
        }
    }
    // The heat maps: 3 × 41 × 41 cells plus colour bars; the bars: 2 × 12 plus the legend.
    let heat = std::fs::read_to_string(dir.join("fuzzy_surfaces.svg")).unwrap();
    assert!(heat.matches("<rect").count() >= 3 * 41 * 41 + 3 * 64);
    let bars = std::fs::read_to_string(dir.join("iae_ratios.svg")).unwrap();
    assert!(bars.matches("<rect").count() >= 24);
    assert!(LABELS.iter().all(|l| bars.contains(l)));
}

#[test]
fn figures_need_the_twelve_recorded_runs() {
    let dir = std::env::temp_dir().join("rafsmc-fig-none");
    assert!(figures::write_all(&dir, &[]).is_err());
    let mut s = Scenario::paper("tracking", "smc").unwrap();
    s.sim.duration = 0.01;
    let runs = run_all(&vec![s; 12], false, None, None, &|_, _| ()).unwrap();
    assert!(figures::write_all(&dir, &runs).unwrap_err().to_string().contains("trajectories"));
}
