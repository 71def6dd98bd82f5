//! The true plant of SPEC A2: the rigid arm plus friction, the disturbance torque τd(t) and the
//! abrupt change of link 3, switched on at the onset time. The controller never sees this; it knows
//! only the nominal [`Arm`].
use nalgebra::Vector3;

use crate::error::check;
use crate::math;
use crate::model::arm::{solve_spd3, Arm, ArmParams, Link3Values};
use crate::model::trig::{sin_cos_small, JointTrig, SMALL_ANGLE};
use crate::model::State;
use crate::Error;

/// `1/√2`, the frequency read from the paper's lost glyphs "( t) / 2".
pub const FRAC_1_SQRT_2: f64 = core::f64::consts::FRAC_1_SQRT_2;
/// `√2`, the frequency read from "( 2 t)".
pub const SQRT_2: f64 = core::f64::consts::SQRT_2;

/// Viscous and static (Coulomb) friction `Fd q̇ + Fs sign(q̇)`, with `sign(0) = 0`.
/// Part of the true plant at all times (not delayed by the onset).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct FrictionConfig {
    /// Switch.
    pub enabled: bool,
    /// Viscous coefficients `fd_i` `[N·m·s/rad]` (paper: 5).
    pub viscous: [f64; 3],
    /// Static friction levels `fs_i` `[N·m]` (paper: 5).
    pub coulomb: [f64; 3],
}

impl Default for FrictionConfig {
    fn default() -> Self {
        FrictionConfig { enabled: true, viscous: [5.0; 3], coulomb: [5.0; 3] }
    }
}

/// A sine or cosine wave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum WaveKind {
    /// `sin(ω t)`.
    Sin,
    /// `cos(ω t)`.
    Cos,
}

/// One term `sin(ω t)` or `cos(ω t)` of the disturbance.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Wave {
    /// sin or cos.
    pub kind: WaveKind,
    /// Angular frequency ω `[rad/s]`.
    pub omega: f64,
}

impl Wave {
    const fn sin(omega: f64) -> Self {
        Wave { kind: WaveKind::Sin, omega }
    }
    const fn cos(omega: f64) -> Self {
        Wave { kind: WaveKind::Cos, omega }
    }
    #[inline]
    fn eval(&self, t: f64) -> f64 {
        match self.kind {
            WaveKind::Sin => math::sin(self.omega * t),
            WaveKind::Cos => math::cos(self.omega * t),
        }
    }
}

/// External torque `τd,i(t) = offset_i + amplitude_i Σ_w wave_{i,w}(t)` `[N·m]` (SPEC A2).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct DisturbanceConfig {
    /// Switch.
    pub enabled: bool,
    /// The constant ("step disturbance of 500 Nm") `[N·m]`.
    pub offset: [f64; 3],
    /// Amplitude of each wave `[N·m]`.
    pub amplitude: [f64; 3],
    /// Four waves per joint.
    pub waves: [[Wave; 4]; 3],
}

impl Default for DisturbanceConfig {
    fn default() -> Self {
        DisturbanceConfig {
            enabled: true,
            offset: [500.0; 3],
            amplitude: [500.0; 3],
            waves: [
                [Wave::sin(2.0), Wave::sin(1.5), Wave::cos(SQRT_2), Wave::sin(FRAC_1_SQRT_2)],
                [Wave::sin(2.0), Wave::sin(1.5), Wave::cos(SQRT_2), Wave::sin(SQRT_2)],
                [Wave::sin(2.0), Wave::sin(1.5), Wave::cos(FRAC_1_SQRT_2), Wave::sin(SQRT_2)],
            ],
        }
    }
}

impl DisturbanceConfig {
    /// The oscillating part `amplitude_i Σ waves` `[N·m]`.
    #[inline]
    pub fn waves_at(&self, t: f64) -> Vector3<f64> {
        Vector3::from_fn(|i, _| self.amplitude[i] * self.waves[i].iter().map(|w| w.eval(t)).sum::<f64>())
    }
}

/// The abrupt change of link 3 at the onset (Fig. 19).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct Link3Change {
    /// Switch.
    pub enabled: bool,
    /// Link 3 after the change.
    pub to: Link3Values,
}

impl Default for Link3Change {
    fn default() -> Self {
        Link3Change { enabled: true, to: Link3Values::PAPER }
    }
}

/// When the uncertainty starts (SPEC A2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum OnsetMode {
    /// τd (all of it) and the link-3 change start at the onset (Sec. 9.2). The default.
    #[default]
    Event,
    /// The sinusoids act from t = 0; the constant and the link-3 change start at the onset.
    Step,
}

/// Onset time and mode.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct OnsetConfig {
    /// Onset `t_c` `[s]` (2 s tracking, 4 s pick-and-place).
    pub time: f64,
    /// [`OnsetMode`].
    pub mode: OnsetMode,
}

impl Default for OnsetConfig {
    fn default() -> Self {
        OnsetConfig { time: 2.0, mode: OnsetMode::Event }
    }
}

/// Everything by which the true plant differs from the nominal model (SPEC A2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct UncertaintyConfig {
    /// Friction (always on when enabled).
    pub friction: FrictionConfig,
    /// External torque τd(t).
    pub disturbance: DisturbanceConfig,
    /// Link-3 change.
    pub link3_change: Link3Change,
    /// Onset.
    pub onset: OnsetConfig,
}

impl UncertaintyConfig {
    /// The paper's uncertainty with onset at `t_c` `[s]`.
    pub fn paper(onset_time: f64) -> Self {
        UncertaintyConfig {
            onset: OnsetConfig { time: onset_time, mode: OnsetMode::Event },
            ..Default::default()
        }
    }

    /// No uncertainty at all: the true plant equals the nominal model.
    pub fn none() -> Self {
        let mut u = Self::default();
        u.friction.enabled = false;
        u.disturbance.enabled = false;
        u.link3_change.enabled = false;
        u
    }

    /// Checks every numeric field.
    pub fn validate(&self) -> Result<(), Error> {
        check::all_non_negative("uncertainty.friction.viscous", &self.friction.viscous)?;
        check::all_non_negative("uncertainty.friction.coulomb", &self.friction.coulomb)?;
        check::all_finite("uncertainty.disturbance.offset", &self.disturbance.offset)?;
        check::all_finite("uncertainty.disturbance.amplitude", &self.disturbance.amplitude)?;
        for joint in &self.disturbance.waves {
            for w in joint {
                check::finite("uncertainty.disturbance.waves.omega", w.omega)?;
            }
        }
        check::positive("uncertainty.link3_change.to.mass", self.link3_change.to.mass)?;
        check::positive("uncertainty.link3_change.to.inertia", self.link3_change.to.inertia)?;
        check::positive("uncertainty.link3_change.to.com_distance", self.link3_change.to.com_distance)?;
        check::finite("uncertainty.onset.time", self.uncertainty_onset())
    }

    fn uncertainty_onset(&self) -> f64 {
        self.onset.time
    }
}

/// The true arm: rigid dynamics of the current link-3 parameters, friction and τd.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant {
    before: Arm,
    after: Arm,
    cfg: UncertaintyConfig,
}

impl Plant {
    /// Builds the plant from the nominal parameters and the uncertainty.
    pub fn new(arm: ArmParams, cfg: UncertaintyConfig) -> Result<Self, Error> {
        cfg.validate()?;
        let before = Arm::new(arm)?;
        let after =
            if cfg.link3_change.enabled { Arm::new(arm.with_link3(&cfg.link3_change.to))? } else { before };
        Ok(Plant { before, after, cfg })
    }

    /// The uncertainty configuration.
    pub fn config(&self) -> &UncertaintyConfig {
        &self.cfg
    }

    /// Whether the step starting at `t_k` `[s]` with control period `h` `[s]` is past the onset:
    /// `t_k ≥ t_c − h/2` (decided once per step, SPEC A6).
    #[inline]
    pub fn onset_active(&self, t_k: f64, h: f64) -> bool {
        t_k >= self.onset_threshold(h)
    }

    /// `t_c − h/2` `[s]`: a step starting at or after it is past the onset
    /// ([`onset_active`](Self::onset_active)).
    #[inline]
    pub(crate) fn onset_threshold(&self, h: f64) -> f64 {
        self.cfg.onset.time - 0.5 * h
    }

    /// The rigid arm in force: link 3 changed once the onset is active.
    #[inline]
    pub fn arm(&self, active: bool) -> &Arm {
        if active {
            &self.after
        } else {
            &self.before
        }
    }

    /// Friction torque `Fd q̇ + Fs sign(q̇)` `[N·m]`.
    #[inline]
    pub fn friction(&self, qd: &Vector3<f64>) -> Vector3<f64> {
        let f = &self.cfg.friction;
        if !f.enabled {
            return Vector3::zeros();
        }
        Vector3::from_fn(|i, _| f.viscous[i] * qd[i] + f.coulomb[i] * math::sign(qd[i]))
    }

    /// External torque τd(t) `[N·m]` given whether the onset is active.
    #[inline]
    pub fn disturbance(&self, t: f64, active: bool) -> Vector3<f64> {
        let d = &self.cfg.disturbance;
        if !d.enabled {
            return Vector3::zeros();
        }
        match (self.cfg.onset.mode, active) {
            (_, true) => Vector3::from(d.offset) + d.waves_at(t),
            (OnsetMode::Step, false) => d.waves_at(t),
            (OnsetMode::Event, false) => Vector3::zeros(),
        }
    }

    /// True-plant acceleration `q̈ = B⁻¹ (τ − C q̇ − g − Fd q̇ − Fs − τd)` `[rad/s²]`.
    /// A singular or non-finite configuration yields NaN, which the simulation reports as divergence.
    #[inline]
    pub fn acceleration(&self, t: f64, x: &State<3>, tau: &Vector3<f64>, active: bool) -> Vector3<f64> {
        self.acceleration_net(x, &(tau - self.disturbance(t, active)), active)
    }

    /// `q̈` for a torque from which τd has already been subtracted (the loop evaluates τd once per
    /// stage time with [`WaveTable`]).
    #[inline]
    pub(crate) fn acceleration_net(
        &self,
        x: &State<3>,
        tau_net: &Vector3<f64>,
        active: bool,
    ) -> Vector3<f64> {
        self.acceleration_net_trig(x, &JointTrig::new(&x.q), tau_net, active)
    }

    /// [`acceleration_net`](Self::acceleration_net) with the sines and cosines of `x.q` at hand.
    #[inline(always)]
    pub(crate) fn acceleration_net_trig(
        &self,
        x: &State<3>,
        trig: &JointTrig<3>,
        tau_net: &Vector3<f64>,
        active: bool,
    ) -> Vector3<f64> {
        let (b, n) = self.arm(active).dynamics_terms_trig(trig, &x.qd);
        let rhs = tau_net - n - self.friction(&x.qd);
        solve_spd3(&b, &rhs).unwrap_or(Vector3::repeat(f64::NAN))
    }

    /// The disturbance's waves prepared for RK4 steps of length `h` `[s]`.
    pub fn wave_table(&self, h: f64) -> WaveTable {
        WaveTable::new(&self.cfg.disturbance, h)
    }

    /// τd at the three RK4 stage times `t0`, `t0 + h/2`, `t0 + h` of one step `[N·m]`.
    #[inline]
    pub fn stage_disturbances(&self, table: &mut WaveTable, t0: f64, active: bool) -> [Vector3<f64>; 3] {
        let d = &self.cfg.disturbance;
        // Same cases as `disturbance`: nothing before an event onset; waves only before a step onset.
        let waves_on = active || self.cfg.onset.mode == OnsetMode::Step;
        if !d.enabled || !waves_on {
            return [Vector3::zeros(); 3];
        }
        let offset = if active { Vector3::from(d.offset) } else { Vector3::zeros() };
        let w = table.waves(t0);
        [offset + w[0], offset + w[1], offset + w[2]]
    }
}

/// Largest number of distinct wave frequencies (4 waves × 3 joints).
const MAX_OMEGAS: usize = 12;

/// The disturbance's waves evaluated for one RK4 step without a `sin_cos` call in the common case.
///
/// `sin_cos(ω t0)` comes from an *anchor* `sin_cos(ω t_a)` at the grid time `t_a = ⌊t0 / T⌋ T`
/// (`T` a power of two with `ω T ≤ SMALL_ANGLE / 2`, so `t_a` is exact) rotated by
/// `δ = ω t0 − ω t_a` ([`JointTrig::advanced`]'s series); the anchor is recomputed when `t_a`
/// changes, about every `T / h` steps. The values depend only on `t0` (never on the history), and
/// lie within about one unit in the last place of `sin_cos(ω t0)`. Each joint's τd at `t0 + b`
/// (`b = 0, h/2, h`) is then a fixed linear combination of those sines and cosines (angle-sum
/// identities, with `sin_cos(ω b)` and the amplitude folded into the coefficients here once).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaveTable {
    omegas: [f64; MAX_OMEGAS],
    n: usize,
    /// Per joint and wave: the index of its ω and, per stage, `(α, β)` with
    /// `amplitude · wave(t0 + b) = α sin ω t0 + β cos ω t0` (`b = 0, h/2, h`).
    slots: [[(usize, [(f64, f64); 3]); 4]; 3],
    /// `slots`' coefficients by stage: per joint and wave, `[α_b]` and `[β_b]` for `b = 0, 1, 2`
    /// and a zero (four stages to a vector, for the lane loop).
    stage_ab: [[[[f64; 4]; 2]; 4]; 3],
    /// Anchor spacing `T` `[s]` (a power of two).
    period: f64,
    /// The anchor in use: `t_a` (NaN before the first), `ω t_a` and `sin_cos(ω t_a)` per ω.
    anchor_t: f64,
    /// `t_a + T`, exact (or `t_a` where that sum would round): the end of the anchor's window.
    anchor_end: f64,
    anchor_arg: [f64; MAX_OMEGAS],
    anchor_sc: [(f64, f64); MAX_OMEGAS],
}

impl WaveTable {
    /// τd at `t0`, `t0 + h/2`, `t0 + h` for `plant` (see [`Plant::stage_disturbances`]).
    pub fn stage_disturbances(&mut self, plant: &Plant, t0: f64, active: bool) -> [Vector3<f64>; 3] {
        plant.stage_disturbances(self, t0, active)
    }

    fn new(d: &DisturbanceConfig, h: f64) -> Self {
        let mut t = WaveTable {
            omegas: [0.0; MAX_OMEGAS],
            n: 0,
            slots: [[(0, [(0.0, 0.0); 3]); 4]; 3],
            stage_ab: [[[[0.0; 4]; 2]; 4]; 3],
            period: 1.0,
            anchor_t: f64::NAN,
            anchor_end: f64::NAN,
            anchor_arg: [0.0; MAX_OMEGAS],
            anchor_sc: [(0.0, 1.0); MAX_OMEGAS],
        };
        for (j, joint) in d.waves.iter().enumerate() {
            let a = d.amplitude[j];
            for (k, w) in joint.iter().enumerate() {
                let idx = match t.omegas[..t.n].iter().position(|&o| o == w.omega) {
                    Some(i) => i,
                    None => {
                        t.omegas[t.n] = w.omega;
                        t.n += 1;
                        t.n - 1
                    }
                };
                let stage = |b: f64| {
                    let (sb, cb) = if b == 0.0 { (0.0, 1.0) } else { math::sin_cos(w.omega * b) };
                    match w.kind {
                        // sin(a + b) = sin a cos b + cos a sin b.
                        WaveKind::Sin => (a * cb, a * sb),
                        // cos(a + b) = cos a cos b − sin a sin b.
                        WaveKind::Cos => (-a * sb, a * cb),
                    }
                };
                let ab = [stage(0.0), stage(0.5 * h), stage(h)];
                t.slots[j][k] = (idx, ab);
                t.stage_ab[j][k] = [[ab[0].0, ab[1].0, ab[2].0, 0.0], [ab[0].1, ab[1].1, ab[2].1, 0.0]];
            }
        }
        let w_max = t.omegas[..t.n].iter().fold(0.0_f64, |m, w| m.max(w.abs()));
        // Largest power of two T with w_max T ≤ SMALL_ANGLE / 2 (bounded for tiny ω).
        while t.period > 1.0 / 1024.0 && w_max * t.period > 0.5 * SMALL_ANGLE {
            t.period *= 0.5;
        }
        while t.period < 1024.0 && w_max * 2.0 * t.period <= 0.5 * SMALL_ANGLE {
            t.period *= 2.0;
        }
        t
    }

    /// Moves the anchor to `t_a = ⌊t0 / T⌋ T` if it is elsewhere; true when it moved.
    #[inline]
    pub(crate) fn refresh_anchor(&mut self, t0: f64) -> bool {
        // Inside the window [t_a, t_a + T) the anchor stays: ⌊t0 / T⌋ T = t_a there, as t0 / T is
        // exact. Two compares instead of a division and a floor, for every RK4 step.
        if self.anchor_t <= t0 && t0 < self.anchor_end {
            return false;
        }
        self.move_anchor(t0)
    }

    /// [`refresh_anchor`](Self::refresh_anchor) past its window (about every `T / h` steps).
    #[inline(never)]
    fn move_anchor(&mut self, t0: f64) -> bool {
        // T is a power of two, so t_a is exact.
        let n = math::floor(t0 / self.period);
        let ta = n * self.period;
        if ta == self.anchor_t {
            return false;
        }
        self.anchor_t = ta;
        // Exact while n + 1 is (|n| < 2⁵³); past that it rounds to n and the window is empty.
        self.anchor_end = (n + 1.0) * self.period;
        for i in 0..self.n {
            self.anchor_arg[i] = self.omegas[i] * ta;
            self.anchor_sc[i] = math::sin_cos(self.anchor_arg[i]);
        }
        true
    }

    /// True when `self` and `other` give the same waves at every time (same frequencies, slots,
    /// coefficients and anchor spacing; the anchor in use does not change a value).
    pub(crate) fn same_waves(&self, other: &Self) -> bool {
        // By bits: a coefficient of −0 and one of +0 can round a zero sum differently.
        let slot = |(i, ab): &(usize, [(f64, f64); 3])| (*i, ab.map(|(a, b)| (a.to_bits(), b.to_bits())));
        let slots = |t: &Self| t.slots.map(|j| j.map(|k| slot(&k)));
        self.n == other.n
            && self.omegas[..self.n]
                .iter()
                .zip(&other.omegas[..other.n])
                .all(|(a, b)| a.to_bits() == b.to_bits())
            && slots(self) == slots(other)
            && self.period.to_bits() == other.period.to_bits()
    }

    /// Per joint and wave: the index of its ω and its per-stage coefficients (the lane loop).
    pub(crate) fn slots(&self) -> &[[(usize, [(f64, f64); 3]); 4]; 3] {
        &self.slots
    }

    /// ω number `i`, `ω t_a` and `sin_cos(ω t_a)` at the anchor in use (the lane loop).
    pub(crate) fn anchor(&self, i: usize) -> (f64, f64, (f64, f64)) {
        (self.omegas[i], self.anchor_arg[i], self.anchor_sc[i])
    }

    /// `slots`' coefficients four stages to a vector (`α`, then `β`; the fourth is zero).
    pub(crate) fn stage_coefficients(&self) -> &[[[[f64; 4]; 2]; 4]; 3] {
        &self.stage_ab
    }

    /// `sin_cos(ω t0)` for every distinct ω (always inlined: returned through memory, the
    /// 192-byte array cost the scalar loop a copy and stalled loads, 7 % of its step).
    #[inline(always)]
    pub(crate) fn phases(&mut self, t0: f64) -> [(f64, f64); MAX_OMEGAS] {
        self.refresh_anchor(t0);
        let mut p = [(0.0, 1.0); MAX_OMEGAS];
        for (i, out) in p.iter_mut().enumerate().take(self.n) {
            let arg = self.omegas[i] * t0;
            let d = arg - self.anchor_arg[i];
            *out = if d.abs() <= SMALL_ANGLE {
                let (sd, cm1) = sin_cos_small(d);
                let (s, c) = self.anchor_sc[i];
                (s + (s * cm1 + c * sd), c + (c * cm1 - s * sd))
            } else {
                // Far from any anchor (ω t0 beyond f64's resolution of T, or non-finite).
                math::sin_cos(arg)
            };
        }
        p
    }

    /// `amplitude_i Σ waves` at `t0`, `t0 + h/2`, `t0 + h`.
    #[inline]
    fn waves(&mut self, t0: f64) -> [Vector3<f64>; 3] {
        let p = self.phases(t0);
        let mut out = [Vector3::zeros(); 3];
        for (j, joint) in self.slots.iter().enumerate() {
            for &(i, ab) in joint {
                let (s, c) = p[i];
                for (o, (a, b)) in out.iter_mut().zip(ab) {
                    o[j] += a * s + b * c;
                }
            }
        }
        out
    }
}
