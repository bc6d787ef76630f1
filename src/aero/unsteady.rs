//! Unsteady circulatory lift: Theodorsen's lift deficiency C(k) by R.T. Jones' two-state
//! approximation (Leishman, Principles of Helicopter Aerodynamics, 2nd ed., §8.4 and
//! §8.14),
//!
//!   C(k) ≈ 1 − A₁ ik/(ik + b₁) − A₂ ik/(ik + b₂),
//!   A₁ = 0.165, b₁ = 0.0455, A₂ = 0.335, b₂ = 0.3,
//!
//! with k = ωb/U the reduced frequency on the semichord b. As states in the rotor's
//! non-dimensional time ψ, at each aerodynamic point,
//!
//!   dz_i/dψ = (U/b) b_i (A_i w − z_i),  i = 1, 2,
//!
//! driven by the quasi-steady circulatory downwash w (the three-quarter-chord normal wind
//! w_b of [`super::section_loads`]), and the circulation takes
//! w_eff = (1 − A₁ − A₂) w + z₁ + z₂ in place of w. For w = ŵ e^{iωt} at constant U,
//! z_i = A_i b_i/(ik + b_i) ŵ and w_eff = C(k) ŵ with C the approximation above; in a
//! steady flow z_i = A_i w and w_eff = w.
//!
//! U is the section's wind speed in its own plane, |w| = √(w_a² + w_b²), the same speed
//! the quasi-steady loads use. It is never negative, so the states decay at the rate
//! b_i|w|/b in reverse flow as well (where the wake of a real section lies ahead of the
//! leading edge and the approximation has no particular meaning, but the equations stay
//! well posed), and only at a stagnation point (|w| → 0) do they stop relaxing.

use num_dual::DualNum;

/// Jones' amplitudes A₁, A₂.
pub(crate) const AMPLITUDES: [f64; 2] = [0.165, 0.335];
/// Jones' reduced-frequency poles b₁, b₂.
pub(crate) const POLES: [f64; 2] = [0.0455, 0.3];
/// The share of the downwash that reaches the circulation without lag, 1 − A₁ − A₂.
pub(crate) const DIRECT: f64 = 1.0 - AMPLITUDES[0] - AMPLITUDES[1];

/// The rates dz_i/dψ of the two lag states of a section of semichord `semichord` (in R)
/// at wind speed `speed` (in ΩR), driven by the downwash `w`, at states `z`; `scale`
/// multiplies the poles (1 for Jones' model; large values take it to its quasi-steady
/// limit, a check).
pub(crate) fn lag_rates<S: DualNum<Primitive = f64> + Copy>(
    speed: S,
    semichord: f64,
    w: S,
    z: [S; 2],
    scale: f64,
) -> [S; 2] {
    std::array::from_fn(|i| speed * (POLES[i] * scale / semichord) * (w * AMPLITUDES[i] - z[i]))
}

/// The finite-state model's lift deficiency at reduced frequency k, as (re, im): Jones'
/// C(k) above.
#[cfg(test)]
pub(crate) fn jones(k: f64) -> (f64, f64) {
    // 1 − Σ A ik/(ik + b) = 1 − Σ A (k² + ikb)/(k² + b²).
    let mut re = 1.0;
    let mut im = 0.0;
    for i in 0..2 {
        let (a, b) = (AMPLITUDES[i], POLES[i]);
        let d = k * k + b * b;
        re -= a * k * k / d;
        im -= a * k * b / d;
    }
    (re, im)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Bessel functions J₀, J₁, Y₀, Y₁ of a real argument 0 < x ≤ 2 by their power series
    /// (Abramowitz & Stegun 9.1.10, 9.1.11, 9.1.13), converged to round-off in 30 terms.
    fn bessel(x: f64) -> [f64; 4] {
        let euler = 0.577_215_664_901_532_9;
        let h = x / 2.0;
        let log = (h.ln() + euler) * 2.0 / PI;
        let (mut j0, mut j1, mut s0, mut s1) = (0.0, 0.0, 0.0, 0.0);
        // term_m = (−1)^m (x/2)^{2m} / (m!)², term1_m = (−1)^m (x/2)^{2m+1} / (m!(m+1)!).
        let (mut t0, mut t1) = (1.0, h);
        let mut harmonic = 0.0; // H_m
        for m in 0..30 {
            let next_harmonic = harmonic + 1.0 / (m as f64 + 1.0);
            j0 += t0;
            j1 += t1;
            // Y₀'s sum: Σ_{m≥1} (−1)^{m+1} H_m (x²/4)^m/(m!)² = −Σ H_m term_m.
            s0 -= harmonic * t0;
            s1 += (harmonic + next_harmonic) * t1;
            let mf = m as f64;
            t0 *= -h * h / ((mf + 1.0) * (mf + 1.0));
            t1 *= -h * h / ((mf + 1.0) * (mf + 2.0));
            harmonic = next_harmonic;
        }
        let y0 = log * j0 + 2.0 / PI * s0;
        let y1 = log * j1 - 2.0 / (PI * x) - s1 / PI;
        [j0, j1, y0, y1]
    }

    /// Theodorsen's C(k) = H₁⁽²⁾(k) / (H₁⁽²⁾(k) + i H₀⁽²⁾(k)), H_n⁽²⁾ = J_n − i Y_n.
    fn theodorsen(k: f64) -> (f64, f64) {
        let [j0, j1, y0, y1] = bessel(k);
        // Numerator J₁ − iY₁; denominator (J₁ + Y₀) + i(J₀ − Y₁).
        let (nr, ni) = (j1, -y1);
        let (dr, di) = (j1 + y0, j0 - y1);
        let d = dr * dr + di * di;
        ((nr * dr + ni * di) / d, (ni * dr - nr * di) / d)
    }

    /// The series against tabulated values: J₀(1) = 0.7651976866, J₁(1) = 0.4400505857,
    /// Y₀(1) = 0.0882569642, Y₁(1) = −0.7812128213 (Abramowitz & Stegun Table 9.1), and
    /// Theodorsen's F + iG against Bisplinghoff, Ashley & Halfman's table (Aeroelasticity,
    /// Table 5-1, four digits): k = 0.1: 0.8319 − 0.1723i; 0.2: 0.7276 − 0.1886i;
    /// 0.5: 0.5979 − 0.1507i; 1.0: 0.5394 − 0.1003i. The table's last digit is the
    /// tolerance.
    #[test]
    fn theodorsens_function_matches_the_tables() {
        let [j0, j1, y0, y1] = bessel(1.0);
        for (got, want) in [
            (j0, 0.765_197_686_6),
            (j1, 0.440_050_585_7),
            (y0, 0.088_256_964_2),
            (y1, -0.781_212_821_3),
        ] {
            assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        }
        for (k, f, g) in [
            (0.1, 0.8319, -0.1723),
            (0.2, 0.7276, -0.1886),
            (0.5, 0.5979, -0.1507),
            (1.0, 0.5394, -0.1003),
        ] {
            let (re, im) = theodorsen(k);
            assert!(
                (re - f).abs() < 1.5e-4 && (im - g).abs() < 1.5e-4,
                "k = {k}: {re} {im}"
            );
        }
    }

    /// The two-state model integrated in time (the rates of [`lag_rates`], fourth-order
    /// Runge–Kutta) under a sinusoidal downwash at constant speed, its settled response's
    /// first harmonic against Theodorsen's exact C(k) at k = 0.05, 0.10, …, 1. Jones' fit
    /// promises a few per cent in magnitude and a few degrees in phase over that range
    /// (Leishman §8.14 compares the curves); WORST_FIT below is what it gives here, and
    /// the test asks 2.5% and 2.5°. The integrator's own error is checked against the
    /// closed form [`jones`] to 1e-5.
    #[test]
    fn finite_state_response_reproduces_theodorsen() {
        let (speed, semichord) = (0.7, 0.0275);
        let mut worst = (0.0_f64, 0.0_f64);
        for step in 1..=20 {
            let k = 0.05 * step as f64;
            let omega = k * speed / semichord;
            // Integrate long enough for the slow state (rate b₁U/b) to settle: 12 of its
            // time constants, then fit one period.
            let settle = 12.0 * semichord / (POLES[0] * speed);
            let period = 2.0 * PI / omega;
            let periods = (settle / period).ceil() + 1.0;
            let steps_per_period = 2000;
            let dt = period / steps_per_period as f64;
            let total = (periods as usize) * steps_per_period;
            let w_at = |t: f64| (omega * t).cos();
            let rate = |t: f64, z: [f64; 2]| lag_rates(speed, semichord, w_at(t), z, 1.0);
            let mut z = [0.0; 2];
            let (mut c, mut s) = (0.0, 0.0);
            for n in 0..total {
                let t = n as f64 * dt;
                if n >= total - steps_per_period {
                    let weff = DIRECT * w_at(t) + z[0] + z[1];
                    c += weff * (omega * t).cos() * 2.0 / steps_per_period as f64;
                    s += weff * (omega * t).sin() * 2.0 / steps_per_period as f64;
                }
                let k1 = rate(t, z);
                let k2 = rate(
                    t + dt / 2.0,
                    [z[0] + dt / 2.0 * k1[0], z[1] + dt / 2.0 * k1[1]],
                );
                let k3 = rate(
                    t + dt / 2.0,
                    [z[0] + dt / 2.0 * k2[0], z[1] + dt / 2.0 * k2[1]],
                );
                let k4 = rate(t + dt, [z[0] + dt * k3[0], z[1] + dt * k3[1]]);
                for i in 0..2 {
                    z[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
            // w_eff = Re(C e^{iωt}) = F cos ωt − G sin ωt.
            let (f, g) = (c, -s);
            let (jr, ji) = jones(k);
            assert!(
                (f - jr).abs() < 1e-5 && (g - ji).abs() < 1e-5,
                "k = {k}: integrated {f} {g}, closed form {jr} {ji}"
            );
            let (tr, ti) = theodorsen(k);
            let magnitude = f.hypot(g) / tr.hypot(ti) - 1.0;
            let phase = (g.atan2(f) - ti.atan2(tr)).to_degrees();
            worst = (worst.0.max(magnitude.abs()), worst.1.max(phase.abs()));
            assert!(
                magnitude.abs() < 0.025 && phase.abs() < 2.5,
                "k = {k}: |C| off by {:.2}%, phase by {phase:.2} deg",
                100.0 * magnitude
            );
        }
        eprintln!(
            "Jones vs Theodorsen, 0 < k <= 1: worst |C| {:.2}%, phase {:.2} deg",
            100.0 * worst.0,
            worst.1
        );
    }
}
