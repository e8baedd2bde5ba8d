//! Rule: a machine is admissible only when its identified Table I is within the paper's
//! tolerances (ω_n ±10 %, δ_n 0.03–0.08, K_qa ±15 %): the default machine is, a machine whose
//! ω_n is 20 % off is not (named in the reasons), on synthetic figures and on the simulated
//! machine with a stiffer oil.

use std::collections::BTreeMap;

use boomlab::control::joint_model::JointFigures;
use boomlab::study::claims::{admissibility, admissible};

fn table(w_lift: f64, d_tilt: f64, k_tilt: f64) -> BTreeMap<String, JointFigures> {
    BTreeMap::from([
        (
            "lift".to_string(),
            JointFigures {
                omega_n_rad_s: w_lift,
                delta_n: 0.05,
                k_qa_rad_s: 1.3,
            },
        ),
        (
            "tilt".to_string(),
            JointFigures {
                omega_n_rad_s: 18.0,
                delta_n: d_tilt,
                k_qa_rad_s: k_tilt,
            },
        ),
    ])
}

#[test]
fn the_admissibility_filter_holds_table_i_tolerances() {
    assert!(admissible(&table(18.0 * 1.09, 0.05, 1.9)).0);
    assert!(admissible(&table(18.0 * 0.91, 0.031, 1.9 * 1.14)).0);
    let (ok, why) = admissible(&table(18.0 * 1.2, 0.05, 1.9));
    assert!(!ok);
    assert_eq!(why.len(), 1, "{why:?}");
    assert!(
        why[0].contains("lift") && why[0].contains("omega_n") && why[0].contains("+20 %"),
        "{why:?}"
    );
    let (ok, why) = admissible(&table(18.0, 0.09, 1.9 * 0.8));
    assert!(!ok && why.len() == 2, "{why:?}");
    assert!(why.iter().any(|w| w.contains("delta_n")) && why.iter().any(|w| w.contains("K_qa")));
}

#[test]
fn the_default_machine_is_admissible_and_a_stiffer_oil_is_not() {
    let m = admissibility(&[]).unwrap();
    assert!(m.admissible, "{:?}", m.reasons);
    // ω_n ∝ √β: 1.44 times the bulk modulus puts ω_n about 19 % above Table I on both joints.
    let stiff = admissibility(&["hydraulics.bulk_modulus_pa=1.296e9".into()]).unwrap();
    assert!(!stiff.admissible);
    for j in ["lift", "tilt"] {
        let w = stiff.table_i[j].omega_n_rad_s / m.table_i[j].omega_n_rad_s;
        assert!((w - 1.2).abs() < 0.03, "{j}: ω_n ratio {w}");
        assert!(
            stiff
                .reasons
                .iter()
                .any(|r| r.starts_with(j) && r.contains("omega_n")),
            "{:?}",
            stiff.reasons
        );
    }
}
