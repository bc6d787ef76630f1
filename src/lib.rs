//! rotoropt: aeroelastic analysis, exact design sensitivities and optimisation of
//! hingeless helicopter rotor blades for low vibration, after Lim & Chopra (1990).
//!
//! # Start here
//!
//! The types a user of the library needs are re-exported at the crate root:
//!
//! ```no_run
//! use rotoropt::{Analysis, InHover, NewtonSettings, Problem};
//!
//! let problem = Problem::from_file("problems/lim-chopra-baseline.json".as_ref())?;
//! let analysis = Analysis::run(&problem, &NewtonSettings::default())?;
//! println!("4/rev vertical hub shear {:.3e}", analysis.report().hub_loads_4p.fz);
//! let stability = rotoropt::stability::stability(&analysis, 180, InHover::Eigenanalysis);
//! println!("{} modes checked", stability.modes.len());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! [`sensitivity::analytic`] gives the exact design derivatives of every [`Output`],
//! [`RotorProblem`] poses a problem file's optimisation for the [`Sqp`] optimiser and
//! [`optimization::run`] runs it in a run directory that survives interruption.
//! [`reports`] assembles what `rotoropt analyze`, `sensitivity` and `stability` print
//! with `--json`, for any user of the library.
//!
//! # The pipeline
//!
//! Data flows one way, one module per stage:
//!
//! 1. [`problem`]: the JSON problem file, validated, and its design variables;
//! 2. [`structure`]: the blade's 15-dof beam elements, whose matrices are the exact
//!    Hessians of one Lagrangian density, assembled for the rotating cantilever;
//! 3. [`modes`]: coupled rotating modes, their names and exact design derivatives;
//! 4. [`flight`], [`time_element`], [`response`]: the trim variables and frames, finite
//!    elements in time, and the coupled trim and periodic response solved by Newton on
//!    the exact Jacobian (the quasi-steady strip airloads and inflow inside it);
//! 5. [`hub_loads`] (the response's top loads layer): force summation and the rotating-
//!    and fixed-frame harmonics, and [`hub_load_breakdown`]: what drives each hub load;
//! 6. [`analysis`]: one trimmed analysis, self-checked, as a report;
//! 7. [`sensitivity`]: exact design derivatives of it (direct and adjoint), named by
//!    [`output`];
//! 8. [`stability`]: Floquet stability of the trimmed blade and its damping derivatives;
//! 9. [`optimization`] and [`sqp`]: the vibration problem and the optimiser
//!    (trust-region SQP with Clarabel QP subproblems).
//!
//! Around them: [`sweep`] runs parametric studies of one property in parallel,
//! [`compare`] sets designs side by side, [`convergence`] studies the loads against the
//! discretisation, [`limits`] estimates what a run will cost before it starts, and
//! [`plots`] and [`figures`] write the SVG figures. The paper's reproduction and the
//! progress bars live on the binary's side, in `src/cli/`.
//!
//! Everything inside is non-dimensional (lengths by R, mass per length by m0, time by
//! 1/Ω, so frequencies are in /rev); an SI problem file is converted as it is read
//! ([`problem::si`]). Angles in problem files are degrees, inside radians.

#![warn(missing_docs, unreachable_pub)]

pub(crate) mod aero;
pub mod analysis;
pub(crate) mod assignment;
pub mod compare;
pub mod convergence;
pub mod figures;
pub(crate) mod files;
pub mod flight;
pub(crate) mod lanes;
pub mod limits;
pub(crate) mod linalg;
pub mod modes;
pub mod optimization;
pub mod output;
pub mod plots;
pub mod problem;
pub(crate) mod quadrature;
pub mod reports;
pub mod response;
pub mod sensitivity;
pub mod shard;
pub mod sqp;
pub mod stability;
pub mod structure;
pub mod sweep;
pub mod time_element;

pub use analysis::hub_load_breakdown;
pub use response::hub_loads;

pub use analysis::{Analysis, AnalysisReport};
pub use optimization::{OptimizationError, RotorProblem, RunOptions};
pub use output::Output;
pub use problem::{DesignVariable, Problem, ProblemError, Property};
pub use response::{ForwardFlight, NewtonSettings, ResponseError};
pub use sensitivity::{GradientMethod, Sensitivities, SensitivityError};
pub use sqp::{NlpProblem, Sqp, SqpSettings, SqpStatus};
pub use stability::{InHover, Stability};
