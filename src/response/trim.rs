//! The vehicle's trim equations at the mean hub loads: force balance, roll and pitch
//! moment about the c.g., and the momentum inflow, with their Jacobian.

use nalgebra::SMatrix;
use num_dual::DualNum;

use super::dual::{jacobian, seeded};
use crate::flight::{self, FlightCondition, TRIM_VARIABLES, Trim};
use crate::structure::element;

/// The trim equations at the mean hub loads (force then moment, shaft axes) and their
/// derivatives with respect to (mean loads, trim): 6 × 12.
pub(crate) fn trim_equations(
    flight: &FlightCondition,
    mean: &[f64; 6],
    trim: &Trim,
) -> ([f64; TRIM_VARIABLES], SMatrix<f64, TRIM_VARIABLES, 12>) {
    let t = trim.to_array();
    let x = seeded(std::array::from_fn(
        |i| if i < 6 { mean[i] } else { t[i - 6] },
    ));
    let out = trim_equations_of(flight, &x);
    (out.map(|o| o.re), jacobian(&out))
}

/// The trim equations: vehicle force balance over the weight, roll and pitch moment
/// about the c.g. over the weight, and momentum inflow over C_W.
pub(crate) fn trim_equations_of<S: DualNum<Primitive = f64> + Copy>(
    flight: &FlightCondition,
    x: &[S; 12],
) -> [S; TRIM_VARIABLES] {
    let force = [x[0], x[1], x[2]];
    let moment = [x[3], x[4], x[5]];
    let (alpha, phi, lambda0) = (x[9], x[10], x[11]);
    let w = flight.weight;
    let gravity = flight::wind_to_shaft(alpha, phi, [S::zero(), S::zero(), S::from(-w)]);
    let drag = flight::wind_to_shaft(alpha, phi, [S::from(flight.drag), S::zero(), S::zero()]);
    let r = flight.hub_from_cg.map(S::from);
    let about_cg = element::cross(&r, &force);
    let air = flight::wind_to_shaft(
        alpha,
        phi,
        [S::from(flight.advance_ratio), S::zero(), S::zero()],
    );
    let lambda = lambda0 - air[2];
    let thrust_coefficient = force[2] / flight.force_unit;
    let momentum = (lambda0 * (air[0] * air[0] + air[1] * air[1] + lambda * lambda).sqrt() * 2.0
        - thrust_coefficient)
        / flight.weight_coefficient;
    [
        (force[0] + gravity[0] + drag[0]) / w,
        (force[1] + gravity[1] + drag[1]) / w,
        (force[2] + gravity[2] + drag[2]) / w,
        (moment[0] + about_cg[0]) / w,
        (moment[1] + about_cg[1]) / w,
        momentum,
    ]
}
