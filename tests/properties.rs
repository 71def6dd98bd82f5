//! Property tests (proptest): invariants over random parameters, inputs and scenarios.
use nalgebra::Vector3;
use proptest::prelude::*;
use rafsmc::core::fuzzy::{PaperSystem, SlopeRule};
use rafsmc::core::{Arm, ArmParams, Dynamics, Scenario};

fn arm_params() -> impl Strategy<Value = ArmParams> {
    (
        prop::array::uniform3(0.1f64..3.0),
        prop::array::uniform3(0.05f64..1.0),
        prop::array::uniform3(0.1f64..50.0),
        prop::array::uniform3(0.01f64..5.0),
        prop::array::uniform3(0.0f64..5.0),
        prop::array::uniform3(0.0f64..0.1),
        prop::array::uniform3(1.0f64..100.0),
    )
        .prop_map(|(a, l, m, i, mm, im, kr)| ArmParams {
            link_length: a,
            com_distance: [l[0] * a[0], l[1] * a[1], l[2] * a[2]],
            link_mass: m,
            link_inertia: i,
            rotor_mass: mm,
            rotor_inertia: im,
            gear_ratio: kr,
            gravity: 9.81,
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn inertia_is_spd_and_dynamics_invert(p in arm_params(), q in prop::array::uniform3(-10.0f64..10.0),
                                          qd in prop::array::uniform3(-5.0f64..5.0),
                                          qdd in prop::array::uniform3(-50.0f64..50.0)) {
        let arm = Arm::new(p).unwrap();
        let (q, qd, qdd) = (Vector3::from(q), Vector3::from(qd), Vector3::from(qdd));
        let b = arm.mass_matrix(&q);
        prop_assert_eq!(b, b.transpose());
        prop_assert!(b.symmetric_eigen().eigenvalues.min() > 0.0);
        let tau = arm.inverse_dynamics(&q, &qd, &qdd);
        let back = arm.forward_dynamics(&q, &qd, &tau).unwrap();
        prop_assert!((back - qdd).abs().max() <= 1e-6 * (1.0 + qdd.abs().max()));
    }

    #[test]
    fn fuzzy_outputs_stay_in_range(s in -5.0f64..5.0, sd in -5.0f64..5.0, e in -0.2f64..0.2, ed in -0.2f64..0.2,
                                   lo in 0.1f64..100.0, width in 0.1f64..1000.0) {
        let f = PaperSystem::fsmc();
        let u = f.evaluate(s, sd);
        prop_assert!(u.abs() <= 1.0);
        prop_assert!((u + f.evaluate(-s, -sd)).abs() <= 1e-15);
        for tuner in [PaperSystem::gain_tuner(lo, lo + width).unwrap(),
                      PaperSystem::slope_tuner(lo, lo + width, SlopeRule::Shrink).unwrap()] {
            let y = tuner.evaluate(e, ed);
            prop_assert!(y >= lo * (1.0 - 1e-12) && y <= (lo + width) * (1.0 + 1e-12));
            prop_assert_eq!(y.to_bits(), tuner.evaluate_full(e, ed).to_bits());
        }
    }

    #[test]
    fn random_scenarios_build_and_step_without_panicking(
        id in prop::sample::select(vec!["smc", "fsmc", "rasmc", "rafsmc-k", "rafsmc-lambda", "rafsmc-k-lambda", "ctc"]),
        exp in prop::sample::select(vec!["tracking", "pick-and-place"]),
        dt in 1e-6f64..2e-3, substeps in 1u32..4, onset in -1.0f64..0.01, mass in 0.1f64..100.0,
        q0 in prop::array::uniform3(-4.0f64..4.0)) {
        let mut s = Scenario::paper(exp, id).unwrap();
        s.sim.dt = dt;
        s.sim.substeps = substeps;
        s.sim.duration = 200.0 * dt;
        s.uncertainty.onset.time = onset;
        s.arm.link_mass[1] = mass;
        s.initial = rafsmc::core::InitialState::Given { q: q0, qd: [0.0; 3] };
        let mut sim = s.build().unwrap();
        let mut n = 0;
        while let Ok(sample) = sim.step() {
            prop_assert!(sample.state.q.iter().all(|x| x.is_finite()));
            n += 1;
        }
        prop_assert!((1..=200).contains(&n));
        prop_assert!(sim.is_done());
    }
}
