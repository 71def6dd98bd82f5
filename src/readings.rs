//! The open readings of SPEC A6 as one value, applied to any [`Scenario`].
use rafsmc_core::control::EstimatorRate;
use rafsmc_core::fuzzy::SlopeRule;
use rafsmc_core::{InitialState, OnsetMode, ReferenceConfig, Scenario};

/// A choice for each reading that moves the paper's ranking; `None` keeps the scenario's value.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Readings {
    /// `Γ = 1/G` (default) or `G`.
    pub estimator_rate: Option<EstimatorRate>,
    /// Λ supervisor table.
    pub slope_rule: Option<SlopeRule>,
    /// When τd and the link-3 change start.
    pub onset: Option<OnsetMode>,
    /// Pick-and-place offset `[rad]` (0 or −π/2).
    pub offset: Option<f64>,
    /// Start state.
    pub initial: Option<InitialState>,
}

impl Readings {
    /// Applies every chosen reading to `s`.
    pub fn apply(&self, s: &mut Scenario) {
        if let Some(r) = self.estimator_rate {
            s.controller.set_estimator_rate(r);
        }
        if let Some(r) = self.slope_rule {
            s.controller.set_slope_rule(r);
        }
        if let Some(m) = self.onset {
            s.uncertainty.onset.mode = m;
        }
        if let (Some(o), ReferenceConfig::PickAndPlace { offset }) = (self.offset, &mut s.reference) {
            *offset = o;
        }
        if let Some(i) = self.initial {
            s.initial = i;
        }
    }

    /// The eight combinations of estimator rate × Λ rule × onset mode, defaults first.
    pub fn study() -> Vec<Readings> {
        let mut out = Vec::new();
        for rate in [EstimatorRate::InverseG, EstimatorRate::G] {
            for rule in [SlopeRule::Shrink, SlopeRule::Grow] {
                for onset in [OnsetMode::Event, OnsetMode::Step] {
                    out.push(Readings {
                        estimator_rate: Some(rate),
                        slope_rule: Some(rule),
                        onset: Some(onset),
                        ..Readings::default()
                    });
                }
            }
        }
        out
    }

    /// A short label such as `rate=1/G rule=shrink onset=event`.
    pub fn label(&self) -> String {
        let rate = match self.estimator_rate {
            Some(EstimatorRate::G) => "G",
            Some(EstimatorRate::InverseG) | None => "1/G",
        };
        let rule = match self.slope_rule {
            Some(SlopeRule::Grow) => "grow",
            Some(SlopeRule::Shrink) | None => "shrink",
        };
        let onset = match self.onset {
            Some(OnsetMode::Step) => "step",
            Some(OnsetMode::Event) | None => "event",
        };
        format!("rate={rate} rule={rule} onset={onset}")
    }
}
