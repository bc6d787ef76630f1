//! The Peters–He inflow states solved with the response and the trim: the coupled
//! Jacobian with the inflow unknowns against central differences of the residual, and
//! Newton's quadratic convergence on the baseline.

use nalgebra::DMatrix;
use rotoropt::analysis::Analysis;
use rotoropt::flight::{self, TRIM_VARIABLES, Trim};
use rotoropt::problem::{InflowModel, PetersHeSettings, Problem, UnsteadyLift};
use rotoropt::response::{ForwardFlight, NewtonSettings, NewtonStep};

mod common;

fn peters_he(settings: Option<PetersHeSettings>) -> Problem {
    let mut p = common::baseline();
    p.flight.inflow = InflowModel::PetersHe;
    p.flight.peters_he = settings;
    p
}

/// The exact Jacobian of the coupled residual with the ten states of M = P = 3 and two
/// fixed-frame harmonics (50 inflow unknowns after the trim) against central differences
/// of the residual, which takes its rows by an independent path (first-order duals, the
/// forcing summed from the airload values, E from the module's harmonic balance), at a
/// state away from the solution: every inflow column, every trim column and every
/// seventh nodal column, all rows (so the inflow rows' derivatives in the nodal
/// unknowns, the trim and the states, and the response and trim rows' in the states).
/// Step 1e-5 as for the other inflow models: truncation ~1e-10 and round-off ~1e-11 of
/// residuals of order 1e-2; every column agrees to 1e-6 of its largest entry.
#[test]
fn coupled_jacobian_with_inflow_states_matches_central_differences() {
    assert_jacobian_matches_central_differences(&peters_he(None));
}

/// The same with `jones` unsteady lift: the lag states' rows in the inflow states (their
/// drive sees the induced inflow), the inflow rows in the lag states (the airloads see
/// z₁ + z₂), every seventh column of the nodal matrix now covering lag columns too.
#[test]
fn coupled_jacobian_with_inflow_and_lag_states_matches_central_differences() {
    let mut p = peters_he(None);
    p.airfoil.unsteady_lift = UnsteadyLift::Jones;
    assert_jacobian_matches_central_differences(&p);
}

fn assert_jacobian_matches_central_differences(problem: &Problem) {
    let model = ForwardFlight::new(problem).unwrap();
    let width = model.width();
    let nodes = model.mesh.nodes();
    let n_resp = nodes * width;
    let n_i = model.inflow_unknowns();
    assert_eq!(n_i, 10 * 5);
    assert_eq!(model.unknowns(), n_resp + TRIM_VARIABLES + n_i);
    let nodal = DMatrix::from_fn(nodes, width, |i, j| 0.01 * ((3 * i + 7 * j) as f64).sin());
    let mut trim = flight::rigid_trim(&model.flight);
    trim.theta_1c = 0.02;
    trim.phi_s = 0.01;
    // Every state and slot nonzero, the (0,1) mean near the trim's uniform inflow.
    let states: Vec<f64> = (0..n_i)
        .map(|k| {
            if k == 0 {
                trim.inflow / 3f64.sqrt()
            } else {
                0.004 * (1.3 * k as f64).cos()
            }
        })
        .collect();
    let at = model.clone().with_inflow_states(&states);
    let (r, jac) = at.residual_and_jacobian(&nodal, &trim);
    // The Jacobian path's residual is the residual function's.
    let direct = at.residual(&nodal, &trim);
    assert!(
        (&r - &direct).amax() <= 1e-12 * direct.amax(),
        "residuals differ"
    );
    let first = n_resp + TRIM_VARIABLES;
    let columns: Vec<usize> = (0..n_resp).step_by(7).chain(n_resp..first + n_i).collect();
    common::assert_columns_match_central_differences(&jac, &columns, 1e-5, 1e-6, |col, delta| {
        let mut x = nodal.clone();
        let mut t = trim.to_array();
        let mut a = states.clone();
        if col < n_resp {
            x[(col / width, col % width)] += delta;
        } else if col < first {
            t[col - n_resp] += delta;
        } else {
            a[col - first] += delta;
        }
        model
            .clone()
            .with_inflow_states(&a)
            .residual(&x, &Trim::from_array(&t))
    });
}

/// Newton's method on the baseline with Peters–He inflow (ten states, two fixed-frame
/// harmonics) from the rigid trim and the trim's uniform inflow, exact steps only: it
/// converges, and once the largest residual is below 1e-2 every full step at least
/// squares it (to a factor 10: r₂ < 10 r₁², which a Jacobian wrong in any inflow block
/// fails, its steps then converging linearly); the rotor is trimmed (`Analysis::run` checks the force summation's balance)
/// and its 4/rev hub loads are finite and nonzero.
#[test]
fn newton_converges_quadratically_with_inflow_states() {
    // Exact steps only (no chord steps), so that each step shows the Jacobian's order.
    let settings = NewtonSettings {
        chord_below: 0.0,
        ..NewtonSettings::default()
    };
    let a = Analysis::run(&peters_he(None), &settings).expect("converges");
    let h = &a.solution.history;
    eprintln!("{}", rotoropt::response::format_history(h));
    assert!(h.iter().all(|s| !s.chord) && h.len() >= 4, "{h:?}");
    let largest = |s: &NewtonStep| {
        s.trim_residual
            .max(s.response_residual)
            .max(s.inflow_residual.expect("the inflow rows are reported"))
    };
    for pair in h.windows(2) {
        let (r1, r2) = (largest(&pair[0]), largest(&pair[1]));
        if pair[0].step_length == 1.0 && r1 < 1e-2 && r1 > 1e-11 {
            assert!(r2 < 10.0 * r1 * r1, "{h:?}");
        }
    }
    assert_eq!(a.solution.inflow.len(), 50);
    let v = a.vibratory_hub_loads();
    assert!(v.iter().all(|x| x.is_finite()) && v[2] > 0.0, "{v:?}");
}

/// Problem files with Peters–He settings: the defaults are M = P = 3 and two harmonics;
/// settings without the model, P below M and too many harmonics for the time mesh are
/// refused naming the field (an optimisation: the next test).
#[test]
fn peters_he_settings_are_validated() {
    let text = std::fs::read_to_string("problems/lim-chopra-baseline.json").unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json["flight"]["inflow"] = "peters_he".into();
    let p = Problem::from_json(&json.to_string(), "ph.json").unwrap();
    assert_eq!(
        p.flight.peters_he_settings(),
        Some(PetersHeSettings {
            azimuthal_harmonics: 3,
            radial_power: 3,
            fixed_frame_harmonics: 2
        })
    );
    let refused = |edit: &dyn Fn(&mut serde_json::Value), path: &str| {
        let mut j = json.clone();
        edit(&mut j);
        let e = Problem::from_json(&j.to_string(), "ph.json").unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with(&format!("ph.json: {path} = ")), "{text}");
    };
    refused(
        &|j| {
            j["flight"]["inflow"] = "drees".into();
            j["flight"]["peters_he"] = serde_json::json!({"radial_power": 3});
        },
        "flight.peters_he",
    );
    refused(
        &|j| {
            j["flight"]["peters_he"] =
                serde_json::json!({"azimuthal_harmonics": 3, "radial_power": 2});
        },
        "flight.peters_he.radial_power",
    );
    refused(
        &|j| j["flight"]["peters_he"] = serde_json::json!({"fixed_frame_harmonics": 3}),
        "flight.peters_he.fixed_frame_harmonics",
    );
}

/// Where the inflow states are not yet carried the answer is refused, never a silently
/// frozen-inflow one: the damping derivatives (and so an optimisation's problem
/// validation, whose damping constraints need them), each naming flight.inflow. The
/// stability analysis carries them (every blade with the states), on Floquet steps that
/// make a multiple of the blades in half steps: 720 are taken, 361 (722 half steps on
/// four blades) refused, saying why. (The design derivatives carry the states:
/// tests/sensitivity.rs.)
#[test]
fn damping_derivatives_and_optimisation_refuse_inflow_states() {
    let p = peters_he(None);
    let settings = NewtonSettings::default();
    let a = Analysis::run(&p, &settings).unwrap();
    let hover = rotoropt::InHover::Eigenanalysis;
    rotoropt::stability::check_steps(&a.model, 720, hover).unwrap();
    let refused = rotoropt::stability::check_steps(&a.model, 361, hover).unwrap_err();
    assert!(refused.contains("multiple of 4"), "{refused}");
    let refused = rotoropt::stability::check_derivatives_model(&a.model).unwrap_err();
    assert!(refused.contains("flight.inflow"), "{refused}");
    let text = std::fs::read_to_string("problems/lim-chopra-optimization.json").unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json["flight"]["inflow"] = "peters_he".into();
    let e = Problem::from_json(&json.to_string(), "opt.json").unwrap_err();
    assert!(
        e.to_string().starts_with("opt.json: flight.inflow = "),
        "{e}"
    );
}

/// A model's inflow states are its solution's only once given: hub loads taken from a
/// new model at a solution's nodal values and trim, without its states, are NaN (not a
/// silently zero induced inflow); with them they are the analysis's to round-off (1e-12
/// relative: `hub_loads` takes the accelerations in its own pass, `Analysis` shares them
/// with its other outputs, so the sums run in another order; 5e-14 measured).
#[test]
fn loads_need_the_solved_inflow_states() {
    let p = peters_he(None);
    let settings = NewtonSettings::default();
    let model = ForwardFlight::new(&p).unwrap();
    let s = model.solve(&settings).unwrap();
    let without = rotoropt::hub_loads::hub_loads(&model, &s.nodal, &s.trim);
    let fourth = |h: &rotoropt::hub_loads::HubLoads| h.fixed_at(4).unwrap().amplitude();
    assert!(fourth(&without).iter().all(|x| x.is_nan()));
    let model = model.with_inflow_states(&s.inflow);
    let with = rotoropt::hub_loads::hub_loads(&model, &s.nodal, &s.trim);
    let a = Analysis::run(&p, &settings).unwrap();
    for (x, y) in fourth(&with).iter().zip(a.vibratory_hub_loads()) {
        assert!((x - y).abs() <= 1e-12 * y.abs(), "{x} against {y}");
    }
}
