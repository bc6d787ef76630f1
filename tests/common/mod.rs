//! Fixtures shared by test files (each test file that uses them says `mod common;`).
//! Each test file compiles this module on its own and uses only some of it.
#![allow(dead_code)]

use rotoropt::problem::{DesignVariableSpec, Problem, Property};

/// The paper's baseline rotor, problems/lim-chopra-baseline.json, as shipped.
pub fn baseline() -> Problem {
    Problem::from_json(
        include_str!("../../problems/lim-chopra-baseline.json"),
        "problems/lim-chopra-baseline.json",
    )
    .expect("the shipped baseline problem is valid")
}

/// The shipped optimisation problem with its design variables replaced by `variables`
/// (kind, lower, upper), all at the 70% span element, which is given 0.01 m0 of
/// non-structural mass so that the mass and inertia constraints have derivatives there.
/// Not validated: the caller cuts it down further first.
pub fn shipped_problem_at_element_3(variables: &[(Property, f64, f64)]) -> Problem {
    let mut p = Problem::from_json(
        include_str!("../../problems/lim-chopra-optimization.json"),
        "problems/lim-chopra-optimization.json",
    )
    .unwrap();
    p.blade.elements[3].nsm = 0.01;
    p.design_variables = variables
        .iter()
        .map(|&(kind, lower, upper)| DesignVariableSpec {
            kind,
            elements: Some(vec![3]),
            lower,
            upper,
            scale: None,
        })
        .collect();
    p
}
