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
