//! rotoropt: aeroelastic analysis, exact design sensitivities and optimisation of
//! hingeless helicopter rotor blades for low vibration, after Lim & Chopra (1990).
//!
//! Data flows one way through the pipeline, one module per stage:
//!
//! 1. [`problem`]: the JSON problem file, validated, and its design variables;
//! 2. [`structure`]: 15-dof beam elements whose matrices are the exact Hessians of one
//!    Lagrangian density, assembled for the rotating cantilever;
//! 3. [`modes`]: coupled rotating modes and their exact design derivatives;
//! 4. [`aero`], [`flight`], [`time_element`], [`response`]: airloads and inflow, the
//!    trim variables and frames, finite elements in time, and the coupled trim and
//!    periodic response solved by Newton on the exact Jacobian;
//! 5. [`hub_loads`] (the response's top loads layer, [`response::hub_loads`]): force
//!    summation and the rotating- and fixed-frame harmonics, and
//!    [`hub_load_breakdown`]: what drives each hub load, by integral and by mode;
//! 6. [`analysis`]: one trimmed analysis as a report;
//! 7. [`sensitivity`]: exact design derivatives of it (direct and adjoint);
//! 8. [`sqp`]: the optimiser (trust-region SQP with Clarabel QP subproblems).
//!
//! [`stability`] gives the Floquet stability of a trimmed blade, [`sweep`] runs
//! parametric studies of one design property in parallel, [`compare`] sets designs side
//! by side, [`convergence`] studies the loads against the discretisation, and [`reproduce`] regenerates
//! the paper's results with a report that sets each of its statements beside ours.
//! [`assignment`] solves the assignment problem that labels exponents and curves by mode.
//! [`plots`] writes SVG, [`figures`] the commands' figures from their reports; [`files`]
//! writes files whole (a temporary renamed into place); [`quadrature`] holds the Gauss
//! rules; [`linalg`] the dense LU and Gaussian elimination; [`lanes`] the many-direction
//! hyper-dual numbers the design derivatives linearise the momenta in.
//!
//! Everything inside is non-dimensional (lengths by R, mass per length by m0, time by
//! 1/Ω, so frequencies are in /rev). Angles in problem files are degrees, inside radians.

#![warn(missing_docs)]

pub mod aero;
pub mod analysis;
pub mod assignment;
pub mod compare;
pub mod convergence;
pub mod figures;
pub mod files;
pub mod flight;
pub use analysis::hub_load_breakdown;
pub use response::hub_loads;
pub mod lanes;
pub mod limits;
pub mod linalg;
pub mod modes;
pub mod optimization;
pub mod output;
pub mod plots;
pub mod problem;
pub mod quadrature;
pub mod reproduce;
pub mod response;
pub mod sensitivity;
pub mod sqp;
pub mod stability;
pub mod structure;
pub mod sweep;
pub mod time_element;
