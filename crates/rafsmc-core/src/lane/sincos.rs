//! `sin` and `cos` of `L` lanes at once, with the bits of `libm::sincos` in every lane.
//!
//! The scalar hot path takes its one transcendental from libm (the fdlibm algorithm: reduction by
//! `π/2` in up to three rounds, then the kernel polynomials of `[−π/4, π/4]`). This is the same
//! algorithm, operation for operation, written without branches so the lanes go through it
//! together: every lane takes the reduction libm would choose for it (the fixed multiples of
//! `π/2` below `9π/4`, else `rint(x·2/π)`), then both kernels. A lane that libm would send down
//! a rare path — a second reduction round (within about `2⁻¹⁶` of a multiple of `π/2`), or
//! `|x| ≥ 2²⁰·π/2` — is recomputed by `libm::sincos` itself. So the lane loop and the scalar
//! simulation agree to the last bit (checked against libm on its path thresholds, near multiples
//! of `π/2` and on random arguments in `tests/lane.rs`; the lane loop against the scalar loop in
//! `tests/sim_lanes.rs`).
use super::{Lanes, Mask};

// The kernel and reduction constants of fdlibm's `__kernel_sin`, `__kernel_cos` and
// `__ieee754_rem_pio2`, by their bits (the values libm uses).
const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549);
const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6);
const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5);
const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D);
const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB);
const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C);
const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C);
const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177);
const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590);
const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD);
const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4);
const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4);
/// `2/π` to 53 bits.
const INV_PIO2: f64 = f64::from_bits(0x3FE4_5F30_6DC9_C883);
/// The first 33 bits of `π/2`: `m·PIO2_1` is exact for the `|m| < 2²⁰` used here.
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
/// `π/2 − PIO2_1`.
const PIO2_1T: f64 = f64::from_bits(0x3DD0_B461_1A62_6331);
/// `1.5·2⁵²`: adding it rounds to an integer, whose low bits are then the mantissa's.
const TO_INT: f64 = 1.5 / f64::EPSILON;

/// The smallest `|x|` whose high word (top 32 bits) is above `hi`: for a finite `|x|`,
/// `high_word(|x|) <= hi` ⟺ `|x| < above(hi)` (bit order is value order).
const fn above(hi: u64) -> f64 {
    f64::from_bits((hi + 1) << 32)
}

// libm's paths by the high word of |x|.
/// At or below: no reduction (|x| ≲ π/4).
const PIO4_HI: u64 = 0x3fe9_21fb;
/// Below: `(x, 1)`.
const TINY_HI: u64 = 0x3e46_a09e;
/// At or below: the fixed multiples `±1` (≲ 3π/4), `±2` (≲ 5π/4), `±3` (≲ 7π/4), `±4` (≲ 9π/4).
const THREE_PIO4_HI: u64 = 0x4002_d97c;
const FIVE_PIO4_HI: u64 = 0x400f_6a7a;
const SEVEN_PIO4_HI: u64 = 0x4015_fdbc;
const NINE_PIO4_HI: u64 = 0x401c_463b;
/// Within the fixed range, the medium reduction near π/2 and π (by the low 20 bits of the high
/// word), 3π/2 and 2π (exact high words).
const HALF_PI_LOW20: u64 = 0x921fb;
const THREE_PIO2_HI: u64 = 0x4012_d97c;
const TWO_PI_HI: u64 = 0x4019_21fb;
/// At or above: the large reduction (|x| ≳ 2²⁰·π/2).
const LARGE_HI: u64 = 0x4139_21fb;
const SIGN: u64 = 1 << 63;

#[inline(always)]
fn not<const L: usize>(m: Mask<L>) -> Mask<L> {
    Mask(m.0.map(|v| !v))
}

/// Lanes where `f(bits)` holds, `f` a comparison of integers (vectorised as such).
#[inline(always)]
fn where_bits<const L: usize>(bits: &[u64; L], f: impl Fn(u64) -> bool) -> Mask<L> {
    let mut m = Mask([0; L]);
    for l in 0..L {
        m.0[l] = (f(bits[l]) as u64).wrapping_neg();
    }
    m
}

/// `1.0` where `m`, else `+0.0`.
#[inline(always)]
fn one_where<const L: usize>(m: Mask<L>) -> Lanes<L> {
    Lanes(core::array::from_fn(|l| f64::from_bits(m.0[l] & 1f64.to_bits())))
}

/// `a` with its sign bit flipped where `m`.
#[inline(always)]
fn negate_where<const L: usize>(m: Mask<L>, a: Lanes<L>) -> Lanes<L> {
    Lanes(core::array::from_fn(|l| f64::from_bits(a.0[l].to_bits() ^ (m.0[l] & SIGN))))
}

/// `(sin x_l, cos x_l)` per lane, each lane the bits of `libm::sincos(x_l)`.
#[inline(always)]
pub(super) fn sin_cos<const L: usize>(x: Lanes<L>) -> (Lanes<L>, Lanes<L>) {
    let bits: [u64; L] = x.0.map(f64::to_bits);
    let ax = x.abs();
    // |x| ≥ ∞ is false for NaN: `!(|x| < ∞)` is the non-finite test.
    let nonfinite = not(ax.lt(Lanes::splat(f64::INFINITY)));
    let tiny = ax.lt(Lanes::splat(above(TINY_HI - 1)));
    let kernel_only = ax.lt(Lanes::splat(above(PIO4_HI)));
    let fixed_range = not(ax.lt(Lanes::splat(above(PIO4_HI)))).and(ax.lt(Lanes::splat(above(NINE_PIO4_HI))));
    let hi = |b: u64| (b >> 32) & 0x7fff_ffff;
    let near = where_bits(&bits, |b| {
        let h = hi(b);
        ((h & 0xfffff == HALF_PI_LOW20) & (h <= FIVE_PIO4_HI)) | (h == THREE_PIO2_HI) | (h == TWO_PI_HI)
    });
    let fixed = fixed_range.and(not(near));
    // The rest of the finite reduced lanes: libm's medium reduction (and, past LARGE_HI, its
    // large one, redone below by libm).
    let medium = not(kernel_only).and(not(fixed)).and(not(nonfinite));
    let n = Lanes::splat(1.0)
        + one_where(not(ax.lt(Lanes::splat(above(THREE_PIO4_HI)))))
        + one_where(not(ax.lt(Lanes::splat(above(FIVE_PIO4_HI)))))
        + one_where(not(ax.lt(Lanes::splat(above(SEVEN_PIO4_HI)))));
    // ±n with x's sign.
    let m_fixed = Lanes(core::array::from_fn(|l| f64::from_bits(n.0[l].to_bits() | (bits[l] & SIGN))));
    // rint(x·2/π), as libm's medium reduction computes it.
    let t = x * Lanes::splat(INV_PIO2) + Lanes::splat(TO_INT);
    let m_medium = t - Lanes::splat(TO_INT);
    let m = Lanes::select(medium, m_medium, Lanes::select(fixed, m_fixed, Lanes::splat(0.0)));
    // One round of the reduction (`m = +0` leaves x: y0 = x and y1 = +0, the kernel-only case).
    let r = x - m * Lanes::splat(PIO2_1);
    let w = m * Lanes::splat(PIO2_1T);
    let y0 = r - w;
    let y1 = (r - y0) - w;

    let z = y0 * y0;
    let zz = z * z;
    let rs = Lanes::splat(S2)
        + z * (Lanes::splat(S3) + z * Lanes::splat(S4))
        + z * zz * (Lanes::splat(S5) + z * Lanes::splat(S6));
    let v = z * y0;
    // `__kernel_sin(x, y, iy)`: `iy = 0` for an unreduced argument, 1 after a reduction.
    let sin0 = y0 + v * (Lanes::splat(S1) + z * rs);
    let sin1 = y0 - ((z * (Lanes::splat(0.5) * y1 - v * rs) - y1) - v * Lanes::splat(S1));
    let sk = Lanes::select(kernel_only, sin0, sin1);
    let rc = z * (Lanes::splat(C1) + z * (Lanes::splat(C2) + z * Lanes::splat(C3)))
        + zz * zz * (Lanes::splat(C4) + z * (Lanes::splat(C5) + z * Lanes::splat(C6)));
    let hz = Lanes::splat(0.5) * z;
    let wc = Lanes::splat(1.0) - hz;
    let ck = wc + (((Lanes::splat(1.0) - wc) - hz) + (z * rc - y0 * y1));

    // The quadrant `m mod 4`: the low mantissa bits of `m + 1.5·2⁵²` (two's complement).
    // n & 3 = 0: (s, c); 1: (c, −s); 2: (−s, −c); 3: (−c, s).
    let q: [u64; L] = (m + Lanes::splat(TO_INT)).0.map(f64::to_bits);
    let odd = where_bits(&q, |b| b & 1 == 1);
    let mut s = negate_where(where_bits(&q, |b| b & 2 == 2), Lanes::select(odd, ck, sk));
    let mut c = negate_where(where_bits(&q, |b| (b + 1) & 2 == 2), Lanes::select(odd, sk, ck));
    // libm's early returns: (x, 1) below 2⁻²⁷·√2, (x − x, x − x) for ±∞ and NaN.
    s = Lanes::select(tiny, x, s);
    c = Lanes::select(tiny, Lanes::splat(1.0), c);
    // libm's own `x − x` (NaN for ±∞ and NaN, keeping a NaN's payload as it does).
    #[allow(clippy::eq_op)]
    let nan = x - x;
    s = Lanes::select(nonfinite, nan, s);
    c = Lanes::select(nonfinite, nan, c);
    // libm's second round (the first left fewer than ~16 bits: x near m·π/2), or its large
    // reduction: those lanes again, by libm.
    let y0_bits: [u64; L] = y0.0.map(f64::to_bits);
    let (mut slow, mut any) = (Mask([0; L]), 0u64);
    for l in 0..L {
        let (ex, ey) = ((bits[l] >> 52) & 0x7ff, (y0_bits[l] >> 52) & 0x7ff);
        let again = (ey + 16 < ex) | (hi(bits[l]) >= LARGE_HI);
        slow.0[l] = medium.0[l] & (again as u64).wrapping_neg();
        any |= slow.0[l];
    }
    if any != 0 {
        rare(x, &slow, &mut s, &mut c);
    }
    (s, c)
}

/// The `slow` lanes (reduced by libm in two or three rounds, or by its large-argument
/// reduction): libm itself.
#[cold]
#[inline(never)]
fn rare<const L: usize>(x: Lanes<L>, slow: &Mask<L>, s: &mut Lanes<L>, c: &mut Lanes<L>) {
    for l in 0..L {
        if slow.0[l] != 0 {
            (s.0[l], c.0[l]) = libm::sincos(x.0[l]);
        }
    }
}
