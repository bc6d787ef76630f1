//! The Peters–He finite-state (generalised dynamic wake) inflow model: its states, radial
//! shape functions, influence-coefficient and apparent-mass matrices, mass-flow
//! parameters and forcing, and the harmonic-balance residual of its equations for steady
//! periodic flight. `response/inflow.rs` solves its states with the response and trim.
//!
//! **References.** The model is Peters & He's: Peters, Boyd & He, "Finite-state
//! induced-flow model for rotors in hover and forward flight", J. Am. Helicopter Soc. 34,
//! 1989; Peters & He, "Correlation of measured induced velocities with a finite-state wake
//! model", J. Am. Helicopter Soc. 36, 1991; Peters & He, "Finite state induced flow
//! models, Part II: three-dimensional rotor disk", J. Aircraft 32(2), 1995. Those papers
//! were not at hand; every form below was read from the one complete public
//! implementation found, AeroDyn 14's generalised dynamic wake (A. Suzuki and A.C.
//! Hansen, University of Utah; OpenFAST repository, `modules/aerodyn14/src/AeroSubs.f90`,
//! routines `FGAMMA`, `HFUNC`, `LMATRIX`, `INFDIST`, `INFINIT`, `XPHI`, `PHIS`), and the
//! normalisation was then checked against linear actuator-disk theory (tests). Pitt &
//! Peters' three-state model is taken as Peters gives it in his Nikolsky lecture (J. Am.
//! Helicopter Soc. 54(1), 011001, 2009, Eqs. 7–10, through a transcription in a public
//! repository; the same L and M appear in several independent public codes).
//!
//! **Conventions.** Non-dimensional on ρ, Ω and R; time is the azimuth ψ = Ωt. The rotor
//! turns anticlockwise seen from above and ψ is measured from downstream (over the tail),
//! as in `flight.rs`. Inflow λ is positive down through the disk, the normal airload
//! positive up (thrust). μ is the in-plane advance ratio, λ the total inflow through the
//! disk (free stream plus induced), χ = atan(μ/λ) the wake skew angle, skewed towards
//! ψ = 0, and X = tan(χ/2) = μ/(V_T + λ).
//!
//! **States.** The induced inflow is
//!
//!   λ_i(r̄, ψ_q, t) = Σ_{r,j} φ_j^r(r̄) [α_j^r(t) cos rψ_q + β_j^r(t) sin rψ_q],
//!
//! r = 0..M the azimuthal harmonic, j = r+1, r+3, … with j − 1 ≤ P (P ≥ M the highest
//! power of r̄), sine states for r ≥ 1 only. With M = P = N the set has (N+1)(N+2)/2
//! states: 1 (N = 0), 3 (N = 1, Pitt & Peters' states), 6, 10 (N = 3, AeroDyn 14's set:
//! (0,1), (0,3), (1,2), (1,4), (2,3), (3,4) cosine, the r ≥ 1 ones sine), 15 (N = 4).
//!
//! **Shape functions.** With H_n^m = (n+m−1)!!(n−m−1)!!/((n+m)!!(n−m)!!), (−1)!! = 0!! = 1,
//!
//!   φ_j^r(r̄) = √((2j+1) H_j^r) Σ_{q=r,r+2,…}^{j−1} r̄^q (−1)^{(q−r)/2} (j+q)!!
//!              / ((q−r)!! (q+r)!! (j−q−1)!!)
//!
//! (AeroDyn 14 `PHIS`; its `XPHI` lists the first six in closed form, the hand values of
//! the tests). These are P̄_j^r(ν)/ν, ν = √(1−r̄²), with P̄ the associated Legendre
//! functions normalised to unit square integral on ν ∈ [0, 1]: the pressure shapes are
//! P̄_n^m(ν) (n + m odd) and the inflow shapes P̄/ν, orthonormal with the weight ν r̄ dr̄.
//! The alternating sum loses about log₁₀ of its largest coefficient in digits: that is
//! 8·10² at j = 9, 2·10⁷ at j = 21, 6·10⁸ at j = 25, so keep P below ~24.
//!
//! **Equations** (AeroDyn 14 `INFDIST`, the form of Peters & He):
//!
//!   [K]{α̇} + [V][L]⁻¹{α} = ½{τ},
//!
//! cosine and sine states separately, L = L^c or L^s:
//!
//! - K = diag(K_n^m), K_n^m = (2/π) H_n^m (AeroDyn's `xMinv` = π/(2H));
//! - L^c_{(r,j),(m,n)} = X^m Γ_jn^rm for r = 0,
//!   L^c = [X^{|m−r|} + (−1)^l X^{m+r}] Γ for r ≥ 1, L^s = [X^{|m−r|} − (−1)^l X^{m+r}] Γ
//!   (r, m ≥ 1), l = min(r, m); rows are the inflow state (r, j), columns the pressure
//!   (m, n);
//! - Γ_jn^rm = (−1)^{(n+j−2r)/2} 2√((2n+1)(2j+1)) / (√(H_n^m H_j^r) (j+n)(j+n+2)((j−n)²−1))
//!   for r + m even; (π/2) sgn(r−m) / (√(H_n^m H_j^r) √((2n+1)(2j+1))) for r + m odd and
//!   |j − n| = 1; 0 otherwise (AeroDyn 14 `FGAMMA`, as remembered in the brief);
//! - V = diag(V_T for the (0,1) state, V for the others), V_T = √(μ² + λ²),
//!   V = (μ² + λ(λ + λ_m))/V_T, λ_m the momentum inflow (`INFDIST`: `Vtotal`, `Vparam`);
//! - τ_n^0 = (1/2π) Σ_q ∫ L_q φ_n^0 dr̄, τ_n^{mc,ms} = (1/π) Σ_q ∫ L_q φ_n^m {cos, sin}(mψ_q)
//!   dr̄, L_q the normal airload per unit span of blade q over ρΩ²R³ (AeroDyn's `tauCos` =
//!   Σ F φ / (πρΩ²R³), halved for r = 0, and then ½τ on the right).
//!
//! So for a thrust C_T, τ_1^0 = √3 C_T/2.
//!
//! **The normalisation, and what one state gives.** With these forms the one-state model
//! (M = P = 0, φ_1^0 = √3, Γ_11^00 = 3/4, K = 2/π) in steady flow gives
//! α = (3/4)(√3 C_T/4)/V_T, an inflow √3 α = (9/8) C_T/(2V_T), not momentum theory's
//! C_T/(2V_T). Nothing is misremembered: every factor above is AeroDyn 14's. It is the
//! Galerkin truncation. The model carries the thrust on the pressure shape
//! P̄_1^0 = √3 ν (zero at the tip), whose exact linear-theory inflow in axial flow,
//! ΔP/(2V) at each point, has the disk mean C_T/(2V) but a P̄-weighted mean
//! (∫ν² r dr/∫ν r dr)/(∫ν 2r dr) = 9/8 of it, and the Galerkin projection weights with
//! P̄. With more radial states the inflow of a uniform loading does converge to
//! C_T/(2V) (tests: 0.23% at P = 24), and that of a linear moment loading to Pitt &
//! Peters' 2C/V. The momentum inflow of the model is AeroDyn's
//! λ_m = (2/√3)(L⁻¹α)_{(0,1)}; in steady flow the (0,1) equation makes it
//! τ̂_1^0/(√3 V_T) = C_T/(2V_T) exactly, momentum theory, whatever the number of states
//! ([`momentum_inflow`]).
//!
//! **The three-state limit.** With λ₀ = φ_1^0 α_1^0 and λ_{c,s} r̄ = φ_2^1(r̄) α_2^{1c,s},
//! and Pitt & Peters' forcing (C_T, C_s, C_c) = (1/π) Σ_q ∫ L_q (1, r̄ sin ψ_q, r̄ cos ψ_q)
//! dr̄ (Peters writes it {C_T, −C_L, −C_M}, C_L and C_M the roll and pitch moments, which
//! with ψ from the tail makes C_L, C_M positive right side down and nose up: our reading
//! of his signs), the apparent masses are Pitt & Peters' exactly, 8/(3π) and 16/(45π).
//! The influence matrix has Pitt & Peters' structure (the same zeros, the antisymmetric
//! X-coupling of λ₀ with C_c and λ_c with C_T, diagonals ∝ 1 ± X²), but its constants
//! are the truncated Galerkin ones: in the order (0, s, c),
//!
//!   L_PH = [[9/16, 0, −(3π/8)X], [0, (75/32)(1+X²), 0], [(3π/8)X, 0, (75/32)(1−X²)]],
//!   L_PP = [[1/2, 0, −(15π/64)X], [0, 2(1+X²), 0], [(15π/64)X, 0, 2(1−X²)]],
//!
//! ratios 9/8, 75/64 and 8/5. No rescaling of the states or the loads reconciles them:
//! L_0c L_c0/(L_00 L_cc) is invariant under diagonal scalings and differs by 32768/16875.
//! So Peters–He with three states is Pitt & Peters' model in form, not in value. (Pitt &
//! Peters' hover diagonal is the exact linear theory, ΔP/(2V) pointwise, fitted by least
//! squares: the limit the Galerkin model converges to with more radial states, tests.)
//!
//! **κ_x.** At zero hub moments Pitt & Peters' L gives λ_c/λ₀ = L_c0/L_00, and
//! κ_x = (15π/32) tan(χ/2) ≈ 1.473 tan(χ/2), whether or not the first state has its own
//! V_T (with [V][L]⁻¹ the steady state is λ = L V⁻¹ C, so both entries of the C_T column
//! are divided by V_T and no V_T/V factor appears). The (15π/23) tan(χ/2) ≈ 2.049
//! tan(χ/2) in `inflow_gradients`, common in public codes (reportedly from the table of
//! linear inflow models in Leishman's book, not checked here), is not what the matrix
//! gives: a misprint of 15π/32, which is also the value public codes attribute to Pitt &
//! Peters (1980, Eq. 22b) and to NDARC's Coleman–Feingold model. Not changed here. (The
//! three-state Peters–He matrix would give (2π/3) tan(χ/2) ≈ 2.094 tan(χ/2).)
//!
//! **Steady periodic flight.** With N_b identical blades, blade q's loads are blade 0's
//! delayed by 2πq/N_b, so the sum over blades in τ keeps only the harmonics of ψ that are
//! multiples of N_b: harmonic kN_b of τ is N_b times that of one blade's contribution
//! (c_m ∫ L_0 φ dr̄ trig(mψ)), and the states, in a flight with constant μ, λ, λ_m (so
//! constant K, V, L), contain the harmonics 0, N_b, …, k_max N_b only ([`Harmonics`],
//! k_max its `count`). The
//! equations are then linear with constant coefficients and hold harmonic by harmonic;
//! [`harmonic_residual`] writes them without inverting L as
//! E = α − L V⁻¹ (½τ − K α̇).

use std::f64::consts::PI;

use num_dual::DualNum;

/// One inflow state: azimuthal harmonic r, radial index j (the shape φ_j^r), and whether
/// it multiplies sin rψ (else cos rψ).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct InflowState {
    pub harmonic: usize,
    pub index: usize,
    pub sine: bool,
}

/// The states of a model of largest azimuthal harmonic M and highest radial power P, in
/// a fixed order: cosine states by r then j, then sine states by r then j.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct StateSet {
    pub max_harmonic: usize,
    pub max_power: usize,
    states: Vec<InflowState>,
}

impl StateSet {
    /// The set for M = `max_harmonic`, P = `max_power` (P ≥ M, else no sine or cosine
    /// state of harmonic M would exist).
    pub(crate) fn new(max_harmonic: usize, max_power: usize) -> Self {
        assert!(max_power >= max_harmonic, "P must be at least M");
        let mut states = Vec::new();
        for sine in [false, true] {
            for r in usize::from(sine)..=max_harmonic {
                // j − 1 = r, r + 2, … ≤ P.
                for j in (r + 1..=max_power + 1).step_by(2) {
                    states.push(InflowState {
                        harmonic: r,
                        index: j,
                        sine,
                    });
                }
            }
        }
        Self {
            max_harmonic,
            max_power,
            states,
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.states.len()
    }

    pub(crate) fn states(&self) -> &[InflowState] {
        &self.states
    }

    /// The position of state (r, j, sine) in the set.
    pub(crate) fn position(&self, harmonic: usize, index: usize, sine: bool) -> Option<usize> {
        self.states
            .iter()
            .position(|s| s.harmonic == harmonic && s.index == index && s.sine == sine)
    }
}

/// n!! for n ≥ −1, with (−1)!! = 0!! = 1, as a float (exact up to 2⁵³).
pub(crate) fn double_factorial(n: i64) -> f64 {
    assert!(n >= -1, "double factorial of {n}");
    let mut product = 1.0;
    let mut k = n;
    while k > 1 {
        product *= k as f64;
        k -= 2;
    }
    product
}

/// H_n^m = (n+m−1)!!(n−m−1)!!/((n+m)!!(n−m)!!), n > m ≥ 0.
pub(crate) fn h(n: usize, m: usize) -> f64 {
    assert!(n > m, "H_n^m needs n > m (n = {n}, m = {m})");
    let (n, m) = (n as i64, m as i64);
    double_factorial(n + m - 1) * double_factorial(n - m - 1)
        / (double_factorial(n + m) * double_factorial(n - m))
}

/// The coefficients c_q of φ_j^r(r̄) = Σ_q c_q r̄^q, index q = 0..j (zero where q − r is
/// odd or q < r).
pub(crate) fn shape_coefficients(r: usize, j: usize) -> Vec<f64> {
    assert!(j > r && (j - r) % 2 == 1, "no shape φ_{j}^{r}");
    let norm = ((2 * j + 1) as f64 * h(j, r)).sqrt();
    let mut c = vec![0.0; j];
    let (ri, ji) = (r as i64, j as i64);
    for q in (r..j).step_by(2) {
        let qi = q as i64;
        let sign = if ((q - r) / 2).is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        c[q] = norm * sign * double_factorial(ji + qi)
            / (double_factorial(qi - ri)
                * double_factorial(qi + ri)
                * double_factorial(ji - qi - 1));
    }
    c
}

/// φ_j^r(r̄).
pub(crate) fn shape(r: usize, j: usize, rbar: f64) -> f64 {
    shape_coefficients(r, j)
        .iter()
        .rev()
        .fold(0.0, |acc, &c| acc * rbar + c)
}

/// Peters & He's Γ_jn^rm: row (r, j), the inflow state; column (m, n), the pressure.
pub(crate) fn gamma(r: usize, j: usize, m: usize, n: usize) -> f64 {
    let root_h = (h(n, m) * h(j, r)).sqrt();
    let odd_product = ((2 * n + 1) * (2 * j + 1)) as f64;
    if (r + m).is_multiple_of(2) {
        // j + n is even here (j − r and n − m are odd), so (n + j − 2r)/2 is an integer.
        let half = (n + j) as i64 / 2 - r as i64;
        let sign = if half % 2 == 0 { 1.0 } else { -1.0 };
        let (jf, nf) = (j as f64, n as f64);
        sign * 2.0 * odd_product.sqrt()
            / (root_h * (jf + nf) * (jf + nf + 2.0) * ((jf - nf) * (jf - nf) - 1.0))
    } else if j.abs_diff(n) == 1 {
        let sign = if r > m { 1.0 } else { -1.0 };
        PI / 2.0 * sign / (root_h * odd_product.sqrt())
    } else {
        0.0
    }
}

/// X = tan(χ/2) of the wake skew χ = atan(μ/λ), as μ/(√(μ²+λ²) + λ), which has no 0/0
/// in hover.
pub(crate) fn skew_parameter<S: DualNum<Primitive = f64> + Copy>(mu: S, lambda: S) -> S {
    mu / ((mu * mu + lambda * lambda).sqrt() + lambda)
}

/// X^p for a small integer power (X^0 = 1 even at X = 0).
fn power<S: DualNum<Primitive = f64> + Copy>(x: S, p: usize) -> S {
    (0..p).fold(S::one(), |acc, _| acc * x)
}

/// The influence-coefficient matrix of the whole set, row-major, rows the inflow states
/// and columns the pressures: L^c among the cosine states, L^s among the sine states,
/// zero between the two.
pub(crate) fn influence_matrix<S: DualNum<Primitive = f64> + Copy>(set: &StateSet, x: S) -> Vec<S> {
    let n = set.len();
    let mut l = vec![S::zero(); n * n];
    for (row, a) in set.states().iter().enumerate() {
        for (col, b) in set.states().iter().enumerate() {
            if a.sine != b.sine {
                continue;
            }
            let (r, m) = (a.harmonic, b.harmonic);
            let g = gamma(r, a.index, m, b.index);
            if g == 0.0 {
                continue;
            }
            let factor = if r == 0 {
                power(x, m)
            } else {
                let near = power(x, r.abs_diff(m));
                let far = power(x, r + m);
                let far = if r.min(m) % 2 == 0 { far } else { -far };
                if a.sine { near - far } else { near + far }
            };
            l[row * n + col] = factor * g;
        }
    }
    l
}

/// The apparent masses K_n^m = (2/π) H_n^m, the diagonal of [K].
pub(crate) fn apparent_mass(set: &StateSet) -> Vec<f64> {
    set.states()
        .iter()
        .map(|s| 2.0 / PI * h(s.index, s.harmonic))
        .collect()
}

/// The flight condition of the mass-flow parameters: in-plane advance ratio μ, total
/// inflow λ (free stream plus induced, positive down), momentum inflow λ_m.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Flow<S> {
    pub mu: S,
    pub lambda: S,
    pub lambda_m: S,
}

impl<S: DualNum<Primitive = f64> + Copy> Flow<S> {
    /// (V_T, V): V_T = √(μ² + λ²) for the (0,1) state, V = (μ² + λ(λ + λ_m))/V_T for the
    /// others.
    pub(crate) fn mass_flow(&self) -> (S, S) {
        let v_t = (self.mu * self.mu + self.lambda * self.lambda).sqrt();
        let v = (self.mu * self.mu + self.lambda * (self.lambda + self.lambda_m)) / v_t;
        (v_t, v)
    }

    /// X = tan(χ/2).
    pub(crate) fn skew(&self) -> S {
        skew_parameter(self.mu, self.lambda)
    }
}

/// The momentum inflow in steady periodic flight from the mean forcing of the (0,1) state:
/// λ_m = (2/√3)(L⁻¹α)_{(0,1)} (AeroDyn 14 `INFDIST`), which the mean of the (0,1)
/// equation makes τ̂_1^0/(√3 V_T) = C_T/(2V_T), momentum theory. A caller that takes λ_m
/// as an unknown adds the equation λ_m = `momentum_inflow`(τ̂, V_T(λ_m)).
pub(crate) fn momentum_inflow<S: DualNum<Primitive = f64> + Copy>(tau_01_mean: S, v_t: S) -> S {
    tau_01_mean / (v_t * 3f64.sqrt())
}

/// The fixed-frame harmonics of steady periodic flight with `blades` identical blades:
/// the mean and cos, sin of k N_b ψ for k = 1..=`count`, slot 0 the mean, slot 2k − 1
/// cos kN_bψ, slot 2k sin kN_bψ. Coefficient arrays are state-major:
/// value[state · len() + slot].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Harmonics {
    pub blades: usize,
    pub count: usize,
}

impl Harmonics {
    pub(crate) fn len(&self) -> usize {
        2 * self.count + 1
    }

    /// The trigonometric function of slot `slot` at ψ: 1, cos kN_bψ or sin kN_bψ.
    pub(crate) fn basis(&self, slot: usize, psi: f64) -> f64 {
        if slot == 0 {
            return 1.0;
        }
        let w = self.frequency(slot) * psi;
        if slot % 2 == 1 { w.cos() } else { w.sin() }
    }

    /// kN_b of slot `slot` (0 for the mean).
    pub(crate) fn frequency(&self, slot: usize) -> f64 {
        (slot.div_ceil(2) * self.blades) as f64
    }
}

/// The harmonic-balance residual of [K]{α̇} + [V][L]⁻¹{α} = ½{τ},
/// E = α − L V⁻¹ (½τ − K α̇), for every state and harmonic slot (state-major, as `alpha`
/// and `tau`); α̇ is the harmonic derivative (cos ωψ → −ω sin ωψ, sin ωψ → ω cos ωψ).
pub(crate) fn harmonic_residual<S: DualNum<Primitive = f64> + Copy>(
    set: &StateSet,
    harmonics: &Harmonics,
    alpha: &[S],
    tau: &[S],
    flow: &Flow<S>,
) -> Vec<S> {
    let n = set.len();
    let h_len = harmonics.len();
    assert_eq!(alpha.len(), n * h_len);
    assert_eq!(tau.len(), n * h_len);
    let mass = apparent_mass(set);
    let l = influence_matrix(set, flow.skew());
    let (v_t, v) = flow.mass_flow();
    // y = V⁻¹(½τ − K α̇), per state and slot.
    let mut y = vec![S::zero(); n * h_len];
    for (s, state) in set.states().iter().enumerate() {
        let speed = if state.harmonic == 0 && state.index == 1 {
            v_t
        } else {
            v
        };
        for slot in 0..h_len {
            let rate = if slot == 0 {
                S::zero()
            } else if slot % 2 == 1 {
                // d/dψ of b sin ωψ gives ωb cos ωψ.
                alpha[s * h_len + slot + 1] * harmonics.frequency(slot)
            } else {
                // d/dψ of a cos ωψ gives −ωa sin ωψ.
                -alpha[s * h_len + slot - 1] * harmonics.frequency(slot)
            };
            y[s * h_len + slot] = (tau[s * h_len + slot] * 0.5 - rate * mass[s]) / speed;
        }
    }
    let mut e = alpha.to_vec();
    for row in 0..n {
        for col in 0..n {
            let lrc = l[row * n + col];
            if lrc == S::zero() {
                continue;
            }
            for slot in 0..h_len {
                e[row * h_len + slot] -= lrc * y[col * h_len + slot];
            }
        }
    }
    e
}

/// The induced inflow λ_i(r̄) at a blade at azimuth `azimuth` at fixed-frame time `time`
/// (both ψ for blade 0; blade q is at ψ + 2πq/N_b) from the states' harmonic
/// coefficients `alpha`.
pub(crate) fn induced_inflow<S: DualNum<Primitive = f64> + Copy>(
    set: &StateSet,
    harmonics: &Harmonics,
    alpha: &[S],
    rbar: f64,
    azimuth: f64,
    time: f64,
) -> S {
    let h_len = harmonics.len();
    let mut total = S::zero();
    for (s, state) in set.states().iter().enumerate() {
        let angle = state.harmonic as f64 * azimuth;
        let trig = if state.sine { angle.sin() } else { angle.cos() };
        let weight = shape(state.harmonic, state.index, rbar) * trig;
        let value: S = (0..h_len)
            .map(|slot| alpha[s * h_len + slot] * harmonics.basis(slot, time))
            .sum();
        total += value * weight;
    }
    total
}

/// The kernel that projects one blade's normal airload ℓ(r̄, ψ) (per unit span, over
/// ρΩ²R³, blade 0 at azimuth ψ) onto the forcing harmonics:
///
///   τ̂[state, slot] = (1/2π) ∫₀^{2π} ∫₀¹ ℓ(r̄, ψ) k(r̄, ψ) dr̄ dψ,
///   k = N_b c_m φ_n^m(r̄) {cos, sin}(mψ) · {1, 2 cos kN_bψ, 2 sin kN_bψ},
///
/// c_0 = 1/(2π), c_m = 1/π: τ(ψ) = c_m Σ_q ∫ ℓ(r̄, ψ + 2πq/N_b) φ trig(mψ_q) dr̄, and the
/// sum over the blades keeps of g(ψ) = c_m ∫ ℓ φ trig dr̄ the harmonics that are multiples
/// of N_b, N_b times over. Returned state-major (value[state · len() + slot]).
pub(crate) fn forcing_kernel(
    set: &StateSet,
    harmonics: &Harmonics,
    rbar: f64,
    psi: f64,
) -> Vec<f64> {
    let h_len = harmonics.len();
    let mut k = forcing_time_factors(set, harmonics, psi);
    for (s, state) in set.states().iter().enumerate() {
        let phi = shape(state.harmonic, state.index, rbar);
        for slot in 0..h_len {
            k[s * h_len + slot] *= phi;
        }
    }
    k
}

/// c_m of a state's forcing, 1/(2π) for r = 0 and 1/π otherwise ([`forcing_kernel`]).
pub(crate) fn forcing_coefficient(state: &InflowState) -> f64 {
    if state.harmonic == 0 {
        0.5 / PI
    } else {
        1.0 / PI
    }
}

/// The kernel of [`forcing_kernel`] without its radial shape, N_b c_m {cos, sin}(mψ) ·
/// {1, 2 cos kN_bψ, 2 sin kN_bψ}: the kernel is separable, so a caller that sums the
/// airloads over the span against φ_n^m first (one integral a state) applies this once a
/// time point.
pub(crate) fn forcing_time_factors(set: &StateSet, harmonics: &Harmonics, psi: f64) -> Vec<f64> {
    let h_len = harmonics.len();
    let mut k = vec![0.0; set.len() * h_len];
    for (s, state) in set.states().iter().enumerate() {
        let c_m = forcing_coefficient(state);
        let angle = state.harmonic as f64 * psi;
        let trig = if state.sine { angle.sin() } else { angle.cos() };
        let base = harmonics.blades as f64 * c_m * trig;
        for slot in 0..h_len {
            let fourier = if slot == 0 { 1.0 } else { 2.0 };
            k[s * h_len + slot] = base * fourier * harmonics.basis(slot, psi);
        }
    }
    k
}

/// τ̂ from one blade's normal airloads `loads[i · n_psi + l]` at radii `rbar[i]` (radial
/// quadrature weights `weights[i]` for ∫dr̄) and the uniform azimuths ψ_l = 2πl/n_psi: the
/// kernel of [`forcing_kernel`] by the trapezoidal rule in ψ, exact when the loads'
/// harmonics stay below n_psi − M − K N_b.
pub(crate) fn project_forcing<S: DualNum<Primitive = f64> + Copy>(
    set: &StateSet,
    harmonics: &Harmonics,
    loads: &[S],
    rbar: &[f64],
    weights: &[f64],
    n_psi: usize,
) -> Vec<S> {
    assert_eq!(rbar.len(), weights.len());
    assert_eq!(loads.len(), rbar.len() * n_psi);
    let mut tau = vec![S::zero(); set.len() * harmonics.len()];
    for (i, (&r, &w)) in rbar.iter().zip(weights).enumerate() {
        for l in 0..n_psi {
            let psi = 2.0 * PI * l as f64 / n_psi as f64;
            let kernel = forcing_kernel(set, harmonics, r, psi);
            let sample = loads[i * n_psi + l] * (w / n_psi as f64);
            for (t, k) in tau.iter_mut().zip(&kernel) {
                *t += sample * *k;
            }
        }
    }
    tau
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::Dual64;

    /// The radial quadrature of the tests: the midpoint rule on `n` cells, exact for
    /// linear integrands and O(n⁻²) for the smooth ones here.
    fn midpoints(n: usize) -> (Vec<f64>, Vec<f64>) {
        let r = (0..n).map(|i| (i as f64 + 0.5) / n as f64).collect();
        (r, vec![1.0 / n as f64; n])
    }

    /// Dense solve by Gaussian elimination with partial pivoting (tests only).
    fn solve(mut a: Vec<f64>, mut b: Vec<f64>) -> Vec<f64> {
        let n = b.len();
        for k in 0..n {
            let p = (k..n)
                .max_by(|&i, &j| a[i * n + k].abs().total_cmp(&a[j * n + k].abs()))
                .unwrap();
            for c in 0..n {
                a.swap(k * n + c, p * n + c);
            }
            b.swap(k, p);
            for i in k + 1..n {
                let f = a[i * n + k] / a[k * n + k];
                for c in k..n {
                    a[i * n + c] -= f * a[k * n + c];
                }
                b[i] -= f * b[k];
            }
        }
        for k in (0..n).rev() {
            let s: f64 = (k + 1..n).map(|c| a[k * n + c] * b[c]).sum();
            b[k] = (b[k] - s) / a[k * n + k];
        }
        b
    }

    /// The steady (mean-only) solution of the harmonic balance: E is affine in α and,
    /// with only mean forcing, the mean slots decouple with ∂E/∂α = 1, so α = −E(0).
    fn steady_solution(
        set: &StateSet,
        harmonics: &Harmonics,
        tau: &[f64],
        flow: &Flow<f64>,
    ) -> Vec<f64> {
        let zero = vec![0.0; tau.len()];
        harmonic_residual(set, harmonics, &zero, tau, flow)
            .iter()
            .map(|e| -e)
            .collect()
    }

    #[test]
    fn state_counts_and_order() {
        // (N+1)(N+2)/2 states for M = P = N: 1, 3, 6, 10, 15, 21, 28.
        for n in 0..7 {
            assert_eq!(StateSet::new(n, n).len(), (n + 1) * (n + 2) / 2);
        }
        assert_eq!(StateSet::new(4, 4).len(), 15);
        // P above M adds radial shapes: (0,1), (0,3), (1,2) cosine, (1,2) sine.
        assert_eq!(StateSet::new(1, 2).len(), 4);
        let set = StateSet::new(2, 2);
        let got: Vec<(usize, usize, bool)> = set
            .states()
            .iter()
            .map(|s| (s.harmonic, s.index, s.sine))
            .collect();
        assert_eq!(
            got,
            [
                (0, 1, false),
                (0, 3, false),
                (1, 2, false),
                (2, 3, false),
                (1, 2, true),
                (2, 3, true)
            ]
        );
        // AeroDyn 14's ten: (0,1) (0,3) (1,2) (1,4) (2,3) (3,4) cosine, the last four sine.
        let aerodyn = StateSet::new(3, 3);
        assert_eq!(aerodyn.len(), 10);
        assert_eq!(aerodyn.position(3, 4, true), Some(9));
    }

    /// H and φ against hand values: H_1^0 = 1, H_2^1 = 2/3, H_3^0 = 4/9, H_3^2 = 8/15,
    /// H_4^1 = 16/45, H_4^3 = 16/35; φ from AeroDyn 14's `XPHI` (its closed forms, "the
    /// results from Mathematica"): √3, √7(1 − 5r̄²/2), √(15/2) r̄, 3√5 r̄ − (21√5/4) r̄³,
    /// √(105/2) r̄²/2, (3√35/4) r̄³. Tolerance round-off.
    #[test]
    fn shape_functions_match_hand_values() {
        for (n, m, want) in [
            (1, 0, 1.0),
            (2, 1, 2.0 / 3.0),
            (3, 0, 4.0 / 9.0),
            (3, 2, 8.0 / 15.0),
            (4, 1, 16.0 / 45.0),
            (4, 3, 16.0 / 35.0),
        ] {
            assert!((h(n, m) - want).abs() < 1e-15, "H_{n}^{m}");
        }
        let s3 = 3f64.sqrt();
        let s5 = 5f64.sqrt();
        let s7 = 7f64.sqrt();
        for x in [0.0, 0.2, 0.55, 0.9, 1.0] {
            let hand = [
                (0, 1, s3),
                (0, 3, s7 * (1.0 - 2.5 * x * x)),
                (1, 2, 7.5f64.sqrt() * x),
                (1, 4, 3.0 * s5 * x - 21.0 * s5 / 4.0 * x.powi(3)),
                (2, 3, 52.5f64.sqrt() / 2.0 * x * x),
                (3, 4, 3.0 * 35f64.sqrt() / 4.0 * x.powi(3)),
            ];
            for (r, j, want) in hand {
                let got = shape(r, j, x);
                assert!(
                    (got - want).abs() < 1e-13,
                    "φ_{j}^{r}({x}) = {got}, want {want}"
                );
            }
        }
        // AeroDyn's rounded decimals: φ_3^0 = 2.645751 − 6.6143783 r̄², φ_1^4 = (6.708204 −
        // 11.73936 r̄²) r̄.
        let c = shape_coefficients(0, 3);
        assert!((c[0] - 2.645751).abs() < 1e-6 && (c[2] + 6.6143783).abs() < 1e-6);
        let c = shape_coefficients(1, 4);
        assert!((c[1] - 6.708204).abs() < 1e-6 && (c[3] + 11.73936).abs() < 1e-5);
    }

    /// One state (M = P = 0): the steady harmonic-balance solution for thrust C_T, the
    /// loads those of a uniform disk pressure (per blade ℓ = 2πr̄ C_T/N_b, so that
    /// Σ_q ∫ ℓ dr̄ = π C_T), in hover and in forward flight. The model's momentum inflow
    /// is momentum theory's C_T/(2√(μ²+λ²)), to round-off; its inflow √3 α is 9/8 of it,
    /// the Galerkin value worked out by hand in the module doc (the P̄_1^0 = √3ν pressure's
    /// exact inflow ΔP/(2V) weighted by P̄: ∫ν²r dr/∫νr dr over ∫2νr dr = (1/4)/(1/3)/(2/3)).
    #[test]
    fn one_state_is_momentum_theory() {
        let set = StateSet::new(0, 0);
        let harmonics = Harmonics {
            blades: 4,
            count: 1,
        };
        let ct = 0.008;
        let hover = (ct / 2.0f64).sqrt();
        for (mu, lambda) in [(0.0, hover), (0.3, 0.04), (0.15, -0.02)] {
            let (rbar, w) = midpoints(50);
            let n_psi = 16;
            let loads: Vec<f64> = rbar
                .iter()
                .flat_map(|&r| vec![2.0 * PI * r * ct / harmonics.blades as f64; n_psi])
                .collect();
            let tau = project_forcing(&set, &harmonics, &loads, &rbar, &w, n_psi);
            // The midpoint rule is exact for the linear integrand.
            assert!((tau[0] - 3f64.sqrt() * ct / 2.0).abs() < 1e-15);
            let v_t = (mu * mu + lambda * lambda).sqrt();
            let momentum = ct / (2.0 * v_t);
            let lambda_m = momentum_inflow(tau[0], v_t);
            assert!((lambda_m / momentum - 1.0).abs() < 1e-14);
            let flow = Flow {
                mu,
                lambda,
                lambda_m,
            };
            let alpha = steady_solution(&set, &harmonics, &tau, &flow);
            let inflow = induced_inflow(&set, &harmonics, &alpha, 0.7, 1.0, 1.0);
            assert!(
                (inflow / momentum - 9.0 / 8.0).abs() < 1e-14,
                "μ = {mu}: {inflow} against {momentum}"
            );
            // The periodic slots stay zero (to the round-off of the azimuth sums).
            assert!(alpha[1..].iter().all(|a| a.abs() < 1e-14 * alpha[0]));
        }
    }

    /// In axial flow with the mass flow frozen (λ_m = 0, so V = V_T, linear theory), the
    /// exact inflow of a pressure ΔP is ΔP/(2V) at each point: uniform C_T/(2V) for a
    /// uniform loading (ℓ = 2πr̄ C_T/N_b per blade), and (2C_c/V) r̄ cos ψ for the linear
    /// ΔP = p r̄ cos ψ (ℓ = 2πr̄ ΔP/N_b, C_c = (1/π)Σ_q∫ℓ_q r̄ cos ψ_q dr̄ = p/4): Pitt &
    /// Peters' hover diagonal 1/2, 2. The reference is this, not the module.
    /// The Galerkin model approaches them as radial states are added: the disk mean of
    /// the first is 9/8, 1.050, 1.0122, 1.0046, 1.0023 of C_T/(2V) at P = 0, 2, 8, 16, 24,
    /// and the least-squares slope of the second 1.172, 1.045, 1.021, 1.006 of 2C_c/V at
    /// P = 1, 5, 9, 21. The test asks monotone decrease and 0.3% and 1% at the finest
    /// (the Galerkin error falls roughly as P^{-1.5}; at P = 24 φ keeps some 7 digits).
    #[test]
    fn more_radial_states_converge_to_linear_theory() {
        let (rbar, w) = midpoints(400);
        let n_psi = 8;
        let v = 0.1;
        let flow = Flow {
            mu: 0.0,
            lambda: v,
            lambda_m: 0.0,
        };
        let harmonics = Harmonics {
            blades: 3,
            count: 0,
        };
        let ct = 0.006;
        let mut last = f64::INFINITY;
        for p in [0, 2, 8, 16, 24] {
            let set = StateSet::new(0, p);
            let loads: Vec<f64> = rbar
                .iter()
                .flat_map(|&r| vec![2.0 * PI * r * ct / 3.0; n_psi])
                .collect();
            let tau = project_forcing(&set, &harmonics, &loads, &rbar, &w, n_psi);
            let alpha = steady_solution(&set, &harmonics, &tau, &flow);
            let mean: f64 = rbar
                .iter()
                .zip(&w)
                .map(|(&r, &wr)| {
                    2.0 * r * wr * induced_inflow(&set, &harmonics, &alpha, r, 0.0, 0.0)
                })
                .sum();
            let error = (mean / (ct / (2.0 * v)) - 1.0).abs();
            assert!(error < last, "P = {p}: {error}");
            last = error;
        }
        assert!(last < 3e-3, "{last}");
        let p = 1.0e-3;
        let cc = p / 4.0;
        let mut last = f64::INFINITY;
        for power in [1, 5, 9, 21] {
            let set = StateSet::new(1, power);
            let loads: Vec<f64> = rbar
                .iter()
                .flat_map(|&r| {
                    (0..n_psi).map(move |l| {
                        let psi = 2.0 * PI * l as f64 / n_psi as f64;
                        2.0 * PI * r / 3.0 * p * r * psi.cos()
                    })
                })
                .collect();
            let tau = project_forcing(&set, &harmonics, &loads, &rbar, &w, n_psi);
            let alpha = steady_solution(&set, &harmonics, &tau, &flow);
            // Least-squares slope λ_c of λ ≈ λ_c r̄ cos ψ: ∫λ_1(r̄) r̄² dr̄ / ∫r̄³ dr̄, λ_1 the
            // cos ψ part at ψ = 0 (the sine states are zero).
            let slope: f64 = rbar
                .iter()
                .zip(&w)
                .map(|(&r, &wr)| {
                    let at_zero = induced_inflow(&set, &harmonics, &alpha, r, 0.0, 0.0);
                    let at_pi = induced_inflow(&set, &harmonics, &alpha, r, PI, 0.0);
                    4.0 * r * r * wr * (at_zero - at_pi) / 2.0
                })
                .sum();
            let error = (slope / (2.0 * cc / v) - 1.0).abs();
            assert!(error < last, "P = {power}: {error}");
            last = error;
        }
        assert!(last < 1e-2, "{last}");
    }

    /// The three-state model (M = P = 1) in Pitt & Peters' variables λ₀ = φ_1^0 α_1^0,
    /// λ_{c,s} r̄ = φ_2^1(r̄) α_2^{1c,s} and forcing (C_T, C_s, C_c) (module doc):
    /// K_PP = 2B⁻¹KA⁻¹ and L_PP = ½ALB with A = diag(√3, √(15/2), √(15/2)) and
    /// B = diag(√3/2, √(15/2), √(15/2)) (τ_1^0 = √3 C_T/2, τ_2^{1c} = √(15/2) C_c from
    /// the forcing definitions). Published (Peters 2009, Eqs. 9–10, order (0, s, c),
    /// forcing {C_T, −C_L, −C_M} = (C_T, C_s, C_c)): M = diag(8/(3π), 16/(45π),
    /// 16/(45π)), L = [[1/2, 0, −15πX/64], [0, 2(1+X²), 0], [15πX/64, 0, 2(1−X²)]]. The
    /// apparent masses agree to round-off. L has the published zeros and signs and the
    /// published X-dependence, entry by entry, with the constants 9/16, 75/32 and 3π/8 of
    /// the truncated Galerkin model (ratios 9/8, 75/64, 8/5; the first two derived by
    /// hand in the module doc, 3π/8 the λ_c-from-C_T entry also found in a public
    /// five-state table, LF31 = 3π/8 tan(χ/2)).
    #[test]
    fn three_states_against_pitt_peters() {
        let set = StateSet::new(1, 1);
        // Our order: (0,1)c, (1,2)c, (1,2)s; Pitt & Peters': 0, s, c.
        let ours = [0, 2, 1];
        let s3 = 3f64.sqrt();
        let s152 = 7.5f64.sqrt();
        assert!((shape(0, 1, 0.3) - s3).abs() < 1e-15);
        assert!((shape(1, 2, 0.3) / 0.3 - s152).abs() < 1e-14);
        let a = [s3, s152, s152];
        let b = [s3 / 2.0, s152, s152];
        let k = apparent_mass(&set);
        let m_pp = [8.0 / (3.0 * PI), 16.0 / (45.0 * PI), 16.0 / (45.0 * PI)];
        for i in 0..3 {
            let got = 2.0 * k[ours[i]] / (b[i] * a[i]);
            assert!((got - m_pp[i]).abs() < 1e-15, "M_{i}{i} = {got}");
        }
        for chi_deg in [0.0, 20.0, 55.0, 80.0] {
            let chi = f64::to_radians(chi_deg);
            let x = (chi / 2.0).tan();
            let l = influence_matrix(&set, x);
            let published = [
                [0.5, 0.0, -15.0 * PI / 64.0 * x],
                [0.0, 2.0 * (1.0 + x * x), 0.0],
                [15.0 * PI / 64.0 * x, 0.0, 2.0 * (1.0 - x * x)],
            ];
            let ratio = [
                [9.0 / 8.0, 0.0, 8.0 / 5.0],
                [0.0, 75.0 / 64.0, 0.0],
                [8.0 / 5.0, 0.0, 75.0 / 64.0],
            ];
            for i in 0..3 {
                for j in 0..3 {
                    let got = 0.5 * a[i] * l[ours[i] * 3 + ours[j]] * b[j];
                    let want = published[i][j] * ratio[i][j];
                    assert!(
                        (got - want).abs() < 1e-14,
                        "χ = {chi_deg}°: L_{i}{j} = {got}, want {want}"
                    );
                }
            }
            // No diagonal rescaling of the states or of the forcing maps one onto the other:
            // L_0c L_c0 / (L_00 L_cc) is invariant under them, and it differs by
            // (8/5)²/((9/8)(75/64)) = 32768/16875 (at X > 0).
            if x > 0.0 {
                let invariant =
                    |m: &dyn Fn(usize, usize) -> f64| m(0, 2) * m(2, 0) / (m(0, 0) * m(2, 2));
                let ph = invariant(&|i, j| l[ours[i] * 3 + ours[j]]);
                let pp = invariant(&|i, j| published[i][j]);
                assert!((ph / pp - 32768.0 / 16875.0).abs() < 1e-12, "{}", ph / pp);
            }
            // κ_x of the published L at zero hub moments: L_c0/L_00 = (15π/32) tan(χ/2).
            assert!((published[2][0] / published[0][0] - 15.0 * PI / 32.0 * x).abs() < 1e-15);
        }
    }

    /// The harmonic residual vanishes at the exact periodic solution, built independently:
    /// six states (M = P = 2), three blades, forcing with harmonics 0, 3, 6, the ODE
    /// K α̇ = ½τ(ψ) − V L⁻¹ α marched by fourth-order Runge–Kutta (L⁻¹α by Gaussian
    /// elimination) for 30 revolutions (the homogeneous solution shrinks some thirtyfold
    /// per revolution, so the start is forgotten to round-off), and its last period's
    /// Fourier coefficients by the trapezoidal rule, spectrally exact for the periodic
    /// solution. The residual comes out at 5e-14 of the largest state (RK4 at 4000 steps
    /// per period, and round-off); the test asks 1e-11.
    #[test]
    fn residual_vanishes_on_the_time_marched_solution() {
        let set = StateSet::new(2, 2);
        let n = set.len();
        let harmonics = Harmonics {
            blades: 3,
            count: 2,
        };
        let h_len = harmonics.len();
        let flow = Flow {
            mu: 0.25,
            lambda: 0.06,
            lambda_m: 0.04,
        };
        let mut tau = vec![0.0; n * h_len];
        for (i, t) in tau.iter_mut().enumerate() {
            *t = 1e-3 * ((i as f64 * 1.7).sin() + 0.3);
        }
        let x = flow.skew();
        let l = influence_matrix(&set, x);
        let k = apparent_mass(&set);
        let (v_t, v) = flow.mass_flow();
        let speed: Vec<f64> = set
            .states()
            .iter()
            .map(|s| {
                if s.harmonic == 0 && s.index == 1 {
                    v_t
                } else {
                    v
                }
            })
            .collect();
        let forcing = |psi: f64| -> Vec<f64> {
            (0..n)
                .map(|s| {
                    (0..h_len)
                        .map(|slot| tau[s * h_len + slot] * harmonics.basis(slot, psi))
                        .sum()
                })
                .collect()
        };
        let rate = |psi: f64, a: &[f64]| -> Vec<f64> {
            let linv_a = solve(l.clone(), a.to_vec());
            let f = forcing(psi);
            (0..n)
                .map(|s| (0.5 * f[s] - speed[s] * linv_a[s]) / k[s])
                .collect()
        };
        let period = 2.0 * PI / harmonics.blades as f64;
        let steps = 4000;
        let dt = period / steps as f64;
        let periods = 30 * harmonics.blades;
        let mut a = vec![0.0; n];
        let mut hat = vec![0.0; n * h_len];
        for p in 0..periods {
            for step in 0..steps {
                let psi = (p * steps + step) as f64 * dt;
                if p == periods - 1 {
                    for s in 0..n {
                        for slot in 0..h_len {
                            let weight = if slot == 0 { 1.0 } else { 2.0 };
                            hat[s * h_len + slot] +=
                                weight * a[s] * harmonics.basis(slot, psi) / steps as f64;
                        }
                    }
                }
                let k1 = rate(psi, &a);
                let y: Vec<f64> = (0..n).map(|s| a[s] + dt / 2.0 * k1[s]).collect();
                let k2 = rate(psi + dt / 2.0, &y);
                let y: Vec<f64> = (0..n).map(|s| a[s] + dt / 2.0 * k2[s]).collect();
                let k3 = rate(psi + dt / 2.0, &y);
                let y: Vec<f64> = (0..n).map(|s| a[s] + dt * k3[s]).collect();
                let k4 = rate(psi + dt, &y);
                for s in 0..n {
                    a[s] += dt / 6.0 * (k1[s] + 2.0 * k2[s] + 2.0 * k3[s] + k4[s]);
                }
            }
        }
        let scale = hat.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let e = harmonic_residual(&set, &harmonics, &hat, &tau, &flow);
        let worst = e.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(worst < 1e-11 * scale, "residual {worst} of states {scale}");
        // The momentum inflow: λ_m = (2/√3)(L⁻¹α)_{(0,1)} of the mean (AeroDyn 14) is
        // τ̂_1^0/(√3 V_T), with six states in forward flight as with one.
        let mean: Vec<f64> = (0..n).map(|s| hat[s * h_len]).collect();
        let linv = solve(l.clone(), mean);
        let aerodyn = 2.0 / 3f64.sqrt() * linv[0];
        let ours = momentum_inflow(tau[0], v_t);
        assert!(
            (aerodyn - ours).abs() < 1e-11 * ours.abs(),
            "{aerodyn} vs {ours}"
        );
        // And it is not trivially small: a perturbed state gives an O(1) residual.
        let mut off = hat.clone();
        off[5] += 0.1 * scale;
        let e = harmonic_residual(&set, &harmonics, &off, &tau, &flow);
        assert!(e.iter().fold(0.0f64, |m, v| m.max(v.abs())) > 0.01 * scale);
    }

    /// The residual's dual-number derivatives against central differences in μ, λ, λ_m,
    /// one state coefficient and one forcing coefficient. Step 1e-6: truncation error
    /// ~1e-12 and round-off ~1e-10 relative to the derivative (the largest difference
    /// found is 8e-11 of it); the test asks 1e-7.
    #[test]
    fn dual_derivatives_match_central_differences() {
        let set = StateSet::new(2, 3);
        let n = set.len();
        let harmonics = Harmonics {
            blades: 4,
            count: 1,
        };
        let h_len = harmonics.len();
        let alpha: Vec<f64> = (0..n * h_len)
            .map(|i| 1e-2 * (i as f64 * 0.9).cos())
            .collect();
        let tau: Vec<f64> = (0..n * h_len)
            .map(|i| 1e-3 * (i as f64 * 1.3).sin())
            .collect();
        let base = [0.2, 0.05, 0.03];
        // Variables: 0 μ, 1 λ, 2 λ_m, 3 α[7], 4 τ[4].
        let evaluate = |which: usize, value: Dual64| -> Vec<Dual64> {
            let mut flow = Flow {
                mu: Dual64::from(base[0]),
                lambda: Dual64::from(base[1]),
                lambda_m: Dual64::from(base[2]),
            };
            let mut a: Vec<Dual64> = alpha.iter().map(|&v| Dual64::from(v)).collect();
            let mut t: Vec<Dual64> = tau.iter().map(|&v| Dual64::from(v)).collect();
            match which {
                0 => flow.mu = value,
                1 => flow.lambda = value,
                2 => flow.lambda_m = value,
                3 => a[7] = value,
                _ => t[4] = value,
            }
            harmonic_residual(&set, &harmonics, &a, &t, &flow)
        };
        let values = [base[0], base[1], base[2], alpha[7], tau[4]];
        for (which, &x0) in values.iter().enumerate() {
            let step = 1e-6;
            let exact = evaluate(which, Dual64::new(x0, 1.0));
            let plus = evaluate(which, Dual64::from(x0 + step));
            let minus = evaluate(which, Dual64::from(x0 - step));
            let scale = exact.iter().fold(0.0f64, |m, e| m.max(e.eps.abs()));
            assert!(scale > 0.0);
            for i in 0..exact.len() {
                let fd = (plus[i].re - minus[i].re) / (2.0 * step);
                assert!(
                    (exact[i].eps - fd).abs() < 1e-7 * scale,
                    "variable {which}, entry {i}: {} vs {fd}",
                    exact[i].eps
                );
            }
        }
    }

    /// The forcing from one blade's loads against the definition evaluated directly: at
    /// fixed-frame times ψ over one period 2π/N_b, τ(ψ) = c_m Σ_q Σ_i w_i ℓ(r̄_i, ψ_q)
    /// φ(r̄_i) trig(mψ_q) over all N_b blades, then its Fourier coefficients (trapezoidal
    /// rule, exact for these trigonometric polynomials). The load has harmonics 0 to 5 of
    /// the blade azimuth, so some alias onto the multiples of N_b = 3 and most do not;
    /// round-off tolerance.
    #[test]
    fn forcing_projection_matches_the_blade_sum() {
        let set = StateSet::new(3, 4);
        let harmonics = Harmonics {
            blades: 3,
            count: 2,
        };
        let h_len = harmonics.len();
        let load = |r: f64, psi: f64| {
            r * r
                * (1.0 - 0.5 * r)
                * (1.0 + 0.3 * psi.cos() + 0.2 * (2.0 * psi).sin() + 0.15 * (3.0 * psi).cos()
                    - 0.1 * (4.0 * psi).sin()
                    + 0.05 * (5.0 * psi).cos()
                    + 0.07 * (6.0 * psi).sin())
        };
        let (rbar, w) = midpoints(7);
        let n_psi = 64;
        let loads: Vec<f64> = rbar
            .iter()
            .flat_map(|&r| (0..n_psi).map(move |l| load(r, 2.0 * PI * l as f64 / n_psi as f64)))
            .collect();
        let got = project_forcing(&set, &harmonics, &loads, &rbar, &w, n_psi);
        let samples = 48;
        let period = 2.0 * PI / harmonics.blades as f64;
        let mut want = vec![0.0; set.len() * h_len];
        for t in 0..samples {
            let psi = period * t as f64 / samples as f64;
            for (s, state) in set.states().iter().enumerate() {
                let c_m = if state.harmonic == 0 {
                    0.5 / PI
                } else {
                    1.0 / PI
                };
                let mut tau = 0.0;
                for q in 0..harmonics.blades {
                    let psi_q = psi + 2.0 * PI * q as f64 / harmonics.blades as f64;
                    let angle = state.harmonic as f64 * psi_q;
                    let trig = if state.sine { angle.sin() } else { angle.cos() };
                    for (&r, &wr) in rbar.iter().zip(&w) {
                        tau += c_m
                            * wr
                            * load(r, psi_q)
                            * shape(state.harmonic, state.index, r)
                            * trig;
                    }
                }
                for slot in 0..h_len {
                    let weight = if slot == 0 { 1.0 } else { 2.0 };
                    want[s * h_len + slot] +=
                        weight * tau * harmonics.basis(slot, psi) / samples as f64;
                }
            }
        }
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert!((g - w).abs() < 1e-14, "entry {i}: {g} vs {w}");
        }
        // The inflow at blade q at time ψ is blade 0's at the same azimuth and time, and
        // the periodic solution repeats blade to blade: λ_i(blade q, ψ) = λ_i(blade 0,
        // ψ + 2πq/N_b) for states with only multiples of N_b.
        let alpha: Vec<f64> = (0..set.len() * h_len).map(|i| (i as f64).sin()).collect();
        for q in 0..harmonics.blades {
            let shift = 2.0 * PI * q as f64 / harmonics.blades as f64;
            let psi = 0.4;
            let blade_q = induced_inflow(&set, &harmonics, &alpha, 0.6, psi + shift, psi);
            let blade_0 = induced_inflow(&set, &harmonics, &alpha, 0.6, psi + shift, psi + shift);
            assert!((blade_q - blade_0).abs() < 1e-12);
        }
    }
}
