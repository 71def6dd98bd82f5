//! The paper's published results as data: Tables 2 and 3 of Amer, Sallam, Elawady (2011), and
//! the ranking they imply.
//!
//! The printed values are sums over samples of an unknown period (SPEC A5), so they are compared
//! as ratios to conventional SMC, not as absolute numbers.
use rafsmc_core::Experiment;

/// One of the paper's result tables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperTable {
    /// Which experiment.
    pub experiment: Experiment,
    /// Where it is printed.
    pub source: &'static str,
    /// IAE per controller (in [`rafsmc_core::ControllerConfig::PAPER_IDS`] order) and joint.
    pub iae: [[f64; 3]; 6],
    /// ITAE per controller and joint, already multiplied by the table's printed scale.
    pub itae: [[f64; 3]; 6],
}

/// Table 2: trajectory tracking (Sec. 9.1).
pub const TABLE_2: PaperTable = PaperTable {
    experiment: Experiment::Tracking,
    source: "Table 2, Appl. Intell. (2011), Sec. 9.1",
    iae: [
        [59.77, 46.33, 53.23],
        [35.76, 22.09, 30.68],
        [30.72, 22.63, 21.86],
        [21.46, 14.76, 14.21],
        [25.52, 19.72, 18.51],
        [8.31, 6.88, 5.64],
    ],
    itae: [
        [124.14, 89.5, 95.01],
        [79.25, 27.09, 50.26],
        [59.09, 36.91, 32.14],
        [41.85, 23.42, 20.51],
        [48.33, 31.27, 26.59],
        [16.82, 13.94, 11.35],
    ],
};

/// Table 3: pick-and-place (Sec. 9.2); its ITAE column is printed in units of 10³.
pub const TABLE_3: PaperTable = PaperTable {
    experiment: Experiment::PickAndPlace,
    source: "Table 3, Appl. Intell. (2011), Sec. 9.2 (ITAE printed ×10³)",
    iae: [
        [792.71, 700.51, 827.45],
        [747.62, 664.49, 584.76],
        [429.15, 425.28, 423.18],
        [206.66, 205.92, 205.56],
        [277.38, 275.52, 274.36],
        [100.78, 101.76, 100.76],
    ],
    itae: [
        [3656.5, 3052.7, 3846.4],
        [1441.6, 1067.6, 848.33],
        [228.97, 197.85, 178.29],
        [56.52, 48.49, 43.64],
        [108.44, 91.40, 79.93],
        [7.54, 7.52, 7.21],
    ],
};

/// The table of `exp`.
pub fn table(exp: Experiment) -> &'static PaperTable {
    match exp {
        Experiment::Tracking => &TABLE_2,
        Experiment::PickAndPlace => &TABLE_3,
    }
}

/// Controller indices sorted by a total, best (smallest) first.
pub fn ranking(totals: &[f64; 6]) -> [usize; 6] {
    let mut idx = [0, 1, 2, 3, 4, 5];
    idx.sort_by(|&a, &b| totals[a].total_cmp(&totals[b]));
    idx
}

/// The paper's ranking of the six controllers by total IAE over the joints, best first.
pub fn paper_ranking(exp: Experiment) -> [usize; 6] {
    let t = table(exp);
    ranking(&t.iae.map(|j| j.iter().sum()))
}

impl PaperTable {
    /// IAE of each controller relative to conventional SMC, per joint.
    pub fn iae_ratio(&self) -> [[f64; 3]; 6] {
        self.iae.map(|row| core::array::from_fn(|j| row[j] / self.iae[0][j]))
    }
}
