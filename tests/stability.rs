//! Aeroelastic stability about the trimmed periodic response.

use rotoropt::analysis::Analysis;
use rotoropt::problem::Problem;
use rotoropt::response::NewtonSettings;
use rotoropt::stability::{self, InHover, Stability};
use rotoropt::structure::DofKind;

mod common;

fn analyse(p: &Problem) -> Analysis {
    Analysis::run(p, &NewtonSettings::default()).unwrap()
}

fn find(s: &Stability, kind: DofKind, index: usize) -> &stability::ModeStability {
    s.modes
        .iter()
        .find(|m| m.kind == kind && m.index == index)
        .unwrap_or_else(|| panic!("no {kind:?} {index} in {s:?}"))
}

/// In hover the coefficients are constant: Floquet theory over a revolution must give the
/// eigenanalysis's exponents to the Runge–Kutta error: with 360 steps a revolution
/// h|λ| reaches 0.47 for the second lag mode, and the exponents agree to 1e-5 /rev.
#[test]
fn hover_floquet_agrees_with_the_eigenanalysis() {
    let mut p = common::baseline();
    p.flight.advance_ratio = 0.0;
    let a = analyse(&p);
    let eigen = stability::stability(&a, 360, InHover::Eigenanalysis);
    let floquet = stability::stability(&a, 360, InHover::Floquet);
    assert_eq!(eigen.method, "hover eigenanalysis");
    assert_eq!(floquet.method, "Floquet");
    for (kind, index) in [
        (DofKind::Lag, 1),
        (DofKind::Flap, 2),
        (DofKind::Lag, 2),
        (DofKind::Torsion, 1),
    ] {
        let (e, f) = (find(&eigen, kind, index), find(&floquet, kind, index));
        assert!(
            (e.real_part - f.real_part).abs() < 1e-5,
            "{kind:?} {index}: {e:?} vs {f:?}"
        );
        assert!(
            (e.frequency_per_rev - f.frequency_per_rev).abs() < 1e-5,
            "{e:?} vs {f:?}"
        );
    }
    assert!(eigen.stable);
}

/// The paper: a uniform aft shift of the c.g. "(say, 35% chord) may result in the torsion
/// mode instability". The torsion mode loses damping as the c.g. moves aft of the
/// elastic axis (25% chord) and the blade is unstable at 35% chord; at the baseline it is
/// stable, with a lightly damped first lag mode.
#[test]
fn an_aft_centre_of_gravity_destabilises_torsion() {
    let damping_at = |chord_fraction: f64| {
        let mut p = common::baseline();
        let offset = (0.25 - chord_fraction) * p.rotor.chord;
        for e in &mut p.blade.elements {
            e.cg_offset = offset;
        }
        p.validate("c.g. sweep").unwrap();
        stability::stability(&analyse(&p), 180, InHover::Eigenanalysis)
    };
    let base = damping_at(0.25);
    assert!(base.stable, "{base:?}");
    let lag = find(&base, DofKind::Lag, 1);
    assert!(
        lag.damping_ratio > 0.0 && lag.damping_ratio < 0.05,
        "{lag:?}"
    );
    let t25 = find(&base, DofKind::Torsion, 1).damping_ratio;
    let t30 = find(&damping_at(0.30), DofKind::Torsion, 1).damping_ratio;
    assert!(t30 < t25, "torsion damping {t25} → {t30}");
    let aft = damping_at(0.35);
    assert!(!aft.stable, "{aft:?}");
}

/// At 180 steps a revolution the 67/rev axial mode's multiplier is below the transition
/// matrix's round-off (its exponent computed from it moved by 20% between two equally
/// exact builds): it is reported as unresolved, with the bound ln(1e-12 |z|max)/2π for
/// its real part and its own frequency, and said so in the notes; at 720 steps it is
/// resolved, and the modes that are resolved at both agree between them to the
/// Runge–Kutta error. The hover eigenanalysis never reports a mode unresolved.
#[test]
fn modes_that_decay_below_round_off_are_reported_as_bounds() {
    let a = analyse(&common::baseline());
    let coarse = stability::stability(&a, 180, InHover::Eigenanalysis);
    let fine = stability::stability(&a, 720, InHover::Eigenanalysis);
    let axial = |s: &Stability| find(s, DofKind::Axial, 2).clone();
    let (c, f) = (axial(&coarse), axial(&fine));
    assert!(c.unresolved && !f.unresolved, "{c:?} {f:?}");
    // The bound: the largest multiplier is the lightly damped lag 1's, e^(2πσ) ≈ 0.94.
    let lag = find(&coarse, DofKind::Lag, 1).real_part;
    let bound = (1e-12f64.ln() + 2.0 * std::f64::consts::PI * lag) / (2.0 * std::f64::consts::PI);
    assert!(
        (c.real_part - bound).abs() < 1e-3,
        "{} against {bound}",
        c.real_part
    );
    assert!(
        f.real_part > c.real_part,
        "{f:?} lies above the bound {c:?}"
    );
    assert!(
        coarse
            .notes()
            .iter()
            .any(|n| n.starts_with("axial 2 decays faster"))
    );
    for m in coarse.modes.iter().filter(|m| !m.unresolved) {
        let other = find(&fine, m.kind, m.index);
        assert!(!other.unresolved);
        assert!(
            (m.real_part - other.real_part).abs() < 0.05,
            "{m:?} {other:?}"
        );
    }
    let mut hover = common::baseline();
    hover.flight.advance_ratio = 0.0;
    let h = stability::stability(&analyse(&hover), 36, InHover::Eigenanalysis);
    assert!(h.modes.iter().all(|m| !m.unresolved), "{h:?}");
}
