//! A branch-free `exp` for the pair loop: std's `f64::exp` is a libm call that does not
//! vectorise. Cody–Waite range reduction, a degree-13 polynomial evaluated with Estrin's
//! scheme, and 2^n built from the exponent bits. Valid on `[EXP_CLAMP, 0]`, where it is
//! within a few ulp of `f64::exp` (tested below).

/// Lower clamp on the exponent `−r²/c3`. `exp(−500) ≈ 7e−218`, so clamping changes
/// nothing a double can resolve next to the attraction term, and it keeps `exp`
/// off its slow underflow path.
pub const EXP_CLAMP: f64 = -500.0;

const LOG2E: f64 = std::f64::consts::LOG2_E;
/// ln 2 split so that `n·LN2_HI` is exact for |n| < 2^11.
const LN2_HI: f64 = 0.693_147_180_369_123_8;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// 1.5·2^52: adding it rounds to the nearest integer and leaves it in the low bits.
const MAGIC: f64 = 6_755_399_441_055_744.0;

/// Taylor coefficients 1/k!, k = 0..13.
const C: [f64; 14] = [
    1.0,
    1.0,
    0.5,
    1.666_666_666_666_666_6e-1,
    4.166_666_666_666_666_4e-2,
    8.333_333_333_333_333e-3,
    1.388_888_888_888_889e-3,
    1.984_126_984_126_984e-4,
    2.480_158_730_158_73e-5,
    2.755_731_922_398_589e-6,
    2.755_731_922_398_589_3e-7,
    2.505_210_838_544_172e-8,
    2.087_675_698_786_81e-9,
    1.605_904_383_682_161_3e-10,
];

/// `exp(x)` for `x` clamped to `[EXP_CLAMP, 0]`.
#[inline(always)]
pub fn exp_neg(x: f64) -> f64 {
    exp_reduced(x.clamp(EXP_CLAMP, 0.0))
}

/// [`exp_neg`] for an `x` that is ≤ 0 or NaN, such as a pair loop's `−r²/c3`: the same
/// bits, without the upper clamp (two vector operations less per 4 or 8 pairs).
#[inline(always)]
pub(crate) fn exp_nonpos(x: f64) -> f64 {
    // `clamp` is `if x < lo { lo }` then `if x > hi { hi }`; the second never fires here.
    exp_reduced(if x < EXP_CLAMP { EXP_CLAMP } else { x })
}

/// The polynomial for an `x` already in `[EXP_CLAMP, 0]` (or NaN).
#[inline(always)]
fn exp_reduced(x: f64) -> f64 {
    let t = x * LOG2E + MAGIC;
    let nf = t - MAGIC;
    let n = (t.to_bits() as i64).wrapping_sub(MAGIC.to_bits() as i64);
    let r = (x - nf * LN2_HI) - nf * LN2_LO;
    // Estrin's scheme: pairs, then pairs of pairs.
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let p01 = C[0] + C[1] * r;
    let p23 = C[2] + C[3] * r;
    let p45 = C[4] + C[5] * r;
    let p67 = C[6] + C[7] * r;
    let p89 = C[8] + C[9] * r;
    let p1011 = C[10] + C[11] * r;
    let p1213 = C[12] + C[13] * r;
    let q0 = p01 + p23 * r2;
    let q1 = p45 + p67 * r2;
    let q2 = p89 + p1011 * r2;
    let q3 = p1213;
    let lo = q0 + q1 * r4;
    let hi = q2 + q3 * r4;
    let p = lo + hi * r8;
    let scale = f64::from_bits(((n + 1023) as u64) << 52);
    p * scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn within_a_few_ulp_of_std_exp_on_the_clamped_range() {
        let mut worst: f64 = 0.0;
        let n = 2_000_000;
        for k in 0..=n {
            let x = EXP_CLAMP * (k as f64 / n as f64);
            let a = exp_neg(x);
            let b = x.exp();
            worst = worst.max(((a - b) / b).abs());
        }
        // A few ulp (ε = 2.2e-16).
        assert!(worst < 4.0 * f64::EPSILON, "worst relative error {worst:e}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert!(exp_neg(-1e6) > 0.0 && exp_neg(-1e6) < 1e-200);
    }

    #[test]
    fn the_nonpositive_variant_gives_the_same_bits() {
        let special = [
            0.0,
            -0.0,
            -1e-300,
            -5e-324,
            EXP_CLAMP,
            -500.000_000_1,
            -1e308,
        ];
        let specials = special.into_iter().chain([f64::NEG_INFINITY, f64::NAN]);
        let sweep = (0..=200_000).map(|k| -1.5e-8 * k as f64 * k as f64);
        for x in specials.chain(sweep) {
            assert_eq!(exp_nonpos(x).to_bits(), exp_neg(x).to_bits(), "x = {x:e}");
        }
    }
}
