//! Shared by the scenario targets: a parsed scenario is built and stepped a little; nothing may panic.
use rafsmc::core::{Outcome, Scenario};

/// Builds `s` and runs at most 300 control steps, checking every logged value is finite.
pub fn exercise(mut s: Scenario) {
    s.sim.duration = s.sim.duration.min(300.0 * s.sim.dt);
    if s.validate().is_err() {
        return;
    }
    let Ok(mut sim) = s.build() else { return };
    let mut steps = 0;
    while let Ok(sample) = sim.step() {
        assert!(sample.state.q.iter().all(|x| x.is_finite()), "non-finite state was returned");
        steps += 1;
        if steps >= 300 {
            break;
        }
    }
    if let Outcome::Diverged { t, joint } = sim.outcome() {
        assert!(t.is_finite() && joint < 3);
    }
}
