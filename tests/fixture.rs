//! The shared arm fixture `tests/data/arm_fixture.json`: Rust values that the Python tests compare
//! the binding against. `RAFSMC_WRITE_FIXTURE=1 cargo test --test fixture` rewrites it.
use nalgebra::Vector3;
use rafsmc::core::{Arm, ArmParams, Dynamics};
use serde_json::{json, Value};

fn states() -> Vec<([f64; 3], [f64; 3], [f64; 3])> {
    vec![
        ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
        ([0.3, -0.7, 1.1], [0.5, -1.0, 2.0], [100.0, -20.0, 5.0]),
        ([-2.0, 1.5, -0.4], [-0.3, 0.2, 0.9], [-400.0, 250.0, 60.0]),
        ([3.1, 2.9, -3.0], [1.7, -2.2, 0.1], [0.0, 0.0, 0.0]),
    ]
}

fn fixture() -> Value {
    let mut cases = Vec::new();
    for (changed, p) in [(false, ArmParams::paper()), (true, ArmParams::paper_link3_changed())] {
        let arm = Arm::new(p).unwrap();
        for (q, qd, tau) in states() {
            let (qv, qdv, tv) = (Vector3::from(q), Vector3::from(qd), Vector3::from(tau));
            let m = |x: nalgebra::Matrix3<f64>| {
                (0..3).map(|i| (0..3).map(|j| x[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>()
            };
            cases.push(json!({
                "link3_changed": changed,
                "q": q, "qd": qd, "tau": tau,
                "mass_matrix": m(arm.mass_matrix(&qv)),
                "coriolis_matrix": m(arm.coriolis_matrix(&qv, &qdv)),
                "gravity": arm.gravity(&qv).as_slice(),
                "forward_dynamics": arm.forward_dynamics(&qv, &qdv, &tv).unwrap().as_slice(),
            }));
        }
    }
    json!({ "cases": cases })
}

#[test]
fn fixture_matches_the_model() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/arm_fixture.json");
    let now = fixture();
    if std::env::var_os("RAFSMC_WRITE_FIXTURE").is_some() {
        std::fs::write(path, serde_json::to_string_pretty(&now).unwrap()).unwrap();
    }
    let stored: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(stored["cases"].as_array().unwrap().len(), 8);
    assert_eq!(
        stored, now,
        "tests/data/arm_fixture.json is stale: RAFSMC_WRITE_FIXTURE=1 cargo test --test fixture"
    );
    assert_eq!(stored["cases"][0]["mass_matrix"][0][0], 95.53);
}
