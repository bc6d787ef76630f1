use super::*;
use crate::problem::ElementProperties;

/// An SI element whose every field has its own value, so that a field converted from
/// the wrong one shows.
fn distinct_element() -> SiElement {
    SiElement {
        length_m: 1.1,
        mass_per_length_kg_m: 1.2,
        ei_flap_n_m2: 1.3,
        ei_lag_n_m2: 1.4,
        gj_n_m2: 1.5,
        ea_n: 1.6,
        k_a_m: 1.7,
        k_m1_m: 1.8,
        k_m2_m: 1.9,
        cg_offset_m: 2.1,
        ac_offset_m: 2.2,
        tension_offset_m: 2.3,
        pretwist_deg: 2.4,
        nsm_kg: 2.5,
        nsm_offset_m: 2.6,
        nsm_station: 0.7,
    }
}

#[test]
fn element_fields_name_both_structs_and_convert_as_the_code_does() {
    let r = Reference {
        radius_m: 3.0,
        rotor_speed_rad_s: 7.0,
        mass_per_length_kg_m: 5.0,
    };
    let si_element = distinct_element();
    let blade = SiBlade {
        elastic_axis_chord: 0.25,
        elements: vec![si_element],
    };
    let nd: ElementProperties = convert::blade_to_nondimensional(&blade, &r).elements[0].clone();
    let (si, nd) = (
        serde_json::to_value(&blade.elements[0]).unwrap(),
        serde_json::to_value(&nd).unwrap(),
    );
    assert_eq!(si.as_object().unwrap().len(), ELEMENT_FIELDS.len());
    assert_eq!(nd.as_object().unwrap().len(), ELEMENT_FIELDS.len());
    for f in &ELEMENT_FIELDS {
        let (s, n) = (
            si[f.si].as_f64().unwrap(),
            nd[f.nondimensional].as_f64().unwrap(),
        );
        let expected = f.quantity.map_or(s, |q| r.to_nondimensional(q, s));
        assert_eq!(n, expected, "{} from {}", f.nondimensional, f.si);
    }
    // The design-variable kinds convert as their element fields.
    for p in Property::ALL {
        let f = ELEMENT_FIELDS
            .iter()
            .find(|f| f.nondimensional == p.name())
            .unwrap();
        assert_eq!(f.quantity, Some(quantity_of(p)), "{}", p.name());
    }
}

#[test]
fn a_refusal_of_the_converted_problem_names_the_si_field_its_value_and_unit() {
    let text = include_str!("../../../problems/lim-chopra-baseline-si.json");
    let si: SiProblem = serde_json::from_str(text).unwrap();
    let r = si.check("f.json").unwrap();
    let error = ProblemError::Invalid {
        file: "f.json".into(),
        path: "blade.elements[2].ei_lag".into(),
        value: "1e6".into(),
        allowed: "must lie in [1e-6, 1e3]".into(),
    };
    assert_eq!(
        messages::in_si_terms(error, &si, &r).to_string(),
        "f.json: blade.elements[2].ei_lag_n_m2 = 179463.32815488 N m^2: ei_lag in units of \
         m0Ω²R⁴ = 1e6: must lie in [1e-6, 1e3]"
    );
    let unchanged = ProblemError::Invalid {
        file: "f.json".into(),
        path: "discretisation.time_order".into(),
        value: "9".into(),
        allowed: "must be from 1 to 8".into(),
    };
    assert_eq!(
        messages::in_si_terms(unchanged, &si, &r).to_string(),
        "f.json: discretisation.time_order = 9: must be from 1 to 8"
    );
}
