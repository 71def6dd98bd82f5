//! The arm model (core `model::arm`) against an independent derivation and physical invariants.
use nalgebra::{Matrix3, Vector3};
use rafsmc::core::model::arm::Link3Values;
use rafsmc::core::{Arm, ArmParams, Dynamics, Error};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// Hyper-dual number `a + b ε1 + c ε2 + d ε1ε2` (ε1² = ε2² = 0): exact first and mixed second
/// derivatives, used to differentiate the Lagrangian written from scratch below.
#[derive(Clone, Copy, Debug)]
struct Hd {
    a: f64,
    b: f64,
    c: f64,
    d: f64,
}

impl Hd {
    fn k(a: f64) -> Self {
        Hd { a, b: 0.0, c: 0.0, d: 0.0 }
    }
    fn sin(self) -> Self {
        let (s, c) = self.a.sin_cos();
        Hd { a: s, b: c * self.b, c: c * self.c, d: c * self.d - s * self.b * self.c }
    }
    fn cos(self) -> Self {
        let (s, c) = self.a.sin_cos();
        Hd { a: c, b: -s * self.b, c: -s * self.c, d: -s * self.d - c * self.b * self.c }
    }
}
impl std::ops::Add for Hd {
    type Output = Hd;
    fn add(self, o: Hd) -> Hd {
        Hd { a: self.a + o.a, b: self.b + o.b, c: self.c + o.c, d: self.d + o.d }
    }
}
impl std::ops::Sub for Hd {
    type Output = Hd;
    fn sub(self, o: Hd) -> Hd {
        Hd { a: self.a - o.a, b: self.b - o.b, c: self.c - o.c, d: self.d - o.d }
    }
}
impl std::ops::Mul for Hd {
    type Output = Hd;
    fn mul(self, o: Hd) -> Hd {
        Hd {
            a: self.a * o.a,
            b: self.a * o.b + self.b * o.a,
            c: self.a * o.c + self.c * o.a,
            d: self.a * o.d + self.b * o.c + self.c * o.b + self.d * o.a,
        }
    }
}
impl std::ops::Mul<Hd> for f64 {
    type Output = Hd;
    fn mul(self, o: Hd) -> Hd {
        Hd { a: self * o.a, b: self * o.b, c: self * o.c, d: self * o.d }
    }
}

/// L = T − V of the arm, from forward kinematics and velocity propagation (no inertia matrix):
/// each body's COM velocity is the previous joint's velocity plus ω × r; rotor i rides on link
/// i−1 and spins at ω_{i−1} + kr_i q̇_i.
fn lagrangian(p: &ArmParams, q: [Hd; 3], qd: [Hd; 3]) -> Hd {
    let zero = Hd::k(0.0);
    let mut phi = zero;
    let mut omega = zero;
    let mut joint_pos = [zero, zero]; // (x, y) of joint i
    let mut joint_vel = [zero, zero];
    let mut kinetic = zero;
    let mut potential = zero;
    for i in 0..3 {
        let omega_prev = omega;
        phi = phi + q[i];
        omega = omega + qd[i];
        let (c, s) = (phi.cos(), phi.sin());
        // Rotor i at joint i: its mass moves with the joint, its spin is ω_{i−1} + kr q̇_i.
        if i > 0 {
            let vv = joint_vel[0] * joint_vel[0] + joint_vel[1] * joint_vel[1];
            kinetic = kinetic + (0.5 * p.rotor_mass[i]) * vv;
            potential = potential + (p.gravity * p.rotor_mass[i]) * joint_pos[1];
        }
        let spin = omega_prev + p.gear_ratio[i] * qd[i];
        kinetic = kinetic + (0.5 * p.rotor_inertia[i]) * spin * spin;
        // Link i COM: r = l_i (cos φ, sin φ); v = v_joint + ω × r.
        let (l, a) = (p.com_distance[i], p.link_length[i]);
        let cx = joint_pos[0] + l * c;
        let cy = joint_pos[1] + l * s;
        let vx = joint_vel[0] - l * (omega * s);
        let vy = joint_vel[1] + l * (omega * c);
        kinetic = kinetic + (0.5 * p.link_mass[i]) * (vx * vx + vy * vy);
        kinetic = kinetic + (0.5 * p.link_inertia[i]) * omega * omega;
        potential = potential + (p.gravity * p.link_mass[i]) * cy;
        let _ = cx;
        joint_pos = [joint_pos[0] + a * c, joint_pos[1] + a * s];
        joint_vel = [joint_vel[0] - a * (omega * s), joint_vel[1] + a * (omega * c)];
    }
    kinetic - potential
}

/// Inverse dynamics from the Euler–Lagrange equations with exact hyper-dual derivatives:
/// τ_a = Σ_b ∂²L/∂q̇_a∂q̇_b q̈_b + Σ_b ∂²L/∂q̇_a∂q_b q̇_b − ∂L/∂q_a. Also returns ∂²L/∂q̇∂q̇ = B.
fn lagrange_inverse_dynamics(
    p: &ArmParams,
    q: [f64; 3],
    qd: [f64; 3],
    qdd: [f64; 3],
) -> ([f64; 3], Matrix3<f64>) {
    let eval = |dq: [(f64, f64); 3], dqd: [(f64, f64); 3]| {
        let qh = [0, 1, 2].map(|i| Hd { a: q[i], b: dq[i].0, c: dq[i].1, d: 0.0 });
        let qdh = [0, 1, 2].map(|i| Hd { a: qd[i], b: dqd[i].0, c: dqd[i].1, d: 0.0 });
        lagrangian(p, qh, qdh)
    };
    let unit = |i: usize, slot: u8| {
        let mut v = [(0.0, 0.0); 3];
        if slot == 1 {
            v[i].0 = 1.0
        } else {
            v[i].1 = 1.0
        }
        v
    };
    let none = [(0.0, 0.0); 3];
    let mut tau = [0.0; 3];
    let mut b = Matrix3::zeros();
    for a in 0..3 {
        let dl_dq = eval(unit(a, 1), none).b;
        let mut t = -dl_dq;
        for c in 0..3 {
            // ∂²L/∂q̇_a∂q̇_c: ε1 on q̇_a, ε2 on q̇_c (both in the velocity slots).
            let mut v = [(0.0, 0.0); 3];
            v[a].0 = 1.0;
            v[c].1 += 1.0;
            let baa = eval(none, v).d;
            b[(a, c)] = baa;
            // ∂²L/∂q̇_a∂q_c.
            let m = eval(unit(c, 2), unit(a, 1)).d;
            t += baa * qdd[c] + m * qd[c];
        }
        tau[a] = t;
    }
    (tau, b)
}

fn random_state(rng: &mut SmallRng) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let mut v = |r: f64| Vector3::from_fn(|_, _| rng.random_range(-r..r));
    (v(std::f64::consts::PI), v(3.0), v(20.0))
}

fn both_arms() -> [Arm; 2] {
    [Arm::new(ArmParams::paper()).unwrap(), Arm::new(ArmParams::paper_link3_changed()).unwrap()]
}

#[test]
fn known_values_at_zero() {
    // Hand computation at q = 0 with the paper's parameters (a = 1, l = 0.5, ml = 10, Il = 1,
    // mm = 1, Im = 0.01, kr = 1):
    //   P11 = ml1 l1² + (mm2+ml2+mm3+ml3) a1² = 2.5 + 22 = 24.5,  P22 = 2.5 + 11 = 13.5,  P33 = 2.5,
    //   P12 = ml2 a1 l2 + (mm3+ml3) a1 a2 = 5 + 11 = 16,  P13 = ml3 a1 l3 = 5,  P23 = ml3 a2 l3 = 5;
    //   b11 = P11+P22+P33 + 2(P12+P13+P23) + Il1+Il2+Il3 + Im1+Im2+Im3 = 40.5 + 52 + 3 + 0.03 = 95.53.
    //   g1 = g0 [(ml1 l1 + (ml2+mm2+ml3+mm3) a1) + (ml2 l2 + (ml3+mm3) a2) + ml3 l3]
    //      = 9.81 (27 + 16 + 5) = 470.88.
    let arm = Arm::paper();
    let b = arm.mass_matrix(&Vector3::zeros());
    assert!((b[(0, 0)] - 95.53).abs() < 1e-12, "b11 = {}", b[(0, 0)]);
    // b33 = P33 + Il3 + kr3² Im3 = 2.5 + 1 + 0.01.
    assert!((b[(2, 2)] - 3.51).abs() < 1e-12);
    let g = arm.gravity(&Vector3::zeros());
    assert!((g[0] - 470.88).abs() < 1e-10, "g1 = {}", g[0]);
    assert!((g[1] - 9.81 * 21.0).abs() < 1e-10);
    assert!((g[2] - 9.81 * 5.0).abs() < 1e-10);
}

#[test]
fn mass_matrix_is_spd_on_random_states() {
    let mut rng = SmallRng::seed_from_u64(11);
    for arm in both_arms() {
        for _ in 0..1000 {
            let (q, _, _) = random_state(&mut rng);
            let b = arm.mass_matrix(&q);
            assert_eq!(b, b.transpose(), "B not symmetric at {q:?}");
            let eig = b.symmetric_eigen().eigenvalues;
            assert!(eig.min() > 0.0, "B not positive definite at {q:?}: {eig:?}");
            assert!(b.cholesky().is_some());
        }
    }
}

#[test]
fn bdot_minus_2c_is_skew_symmetric() {
    let mut rng = SmallRng::seed_from_u64(12);
    for arm in both_arms() {
        for _ in 0..200 {
            let (q, qd, _) = random_state(&mut rng);
            let eps = 1e-6;
            let bdot = (arm.mass_matrix(&(q + qd * eps)) - arm.mass_matrix(&(q - qd * eps))) / (2.0 * eps);
            let n = bdot - 2.0 * arm.coriolis_matrix(&q, &qd);
            let asym = (n + n.transpose()).abs().max();
            let scale = n.abs().max().max(1.0);
            assert!(asym <= 1e-6 * scale, "N + Nᵀ = {asym:e} (scale {scale:e})");
        }
    }
}

#[test]
fn agrees_with_independent_lagrangian_derivation() {
    let mut rng = SmallRng::seed_from_u64(13);
    let params = [
        ArmParams::paper(),
        ArmParams::paper_link3_changed(),
        // Unequal parameters everywhere, so a swapped index cannot hide.
        ArmParams {
            link_length: [0.7, 1.3, 0.9],
            com_distance: [0.3, 0.6, 0.4],
            link_mass: [4.0, 7.0, 2.5],
            link_inertia: [0.2, 0.5, 0.1],
            rotor_mass: [0.8, 1.7, 0.6],
            rotor_inertia: [0.02, 0.03, 0.05],
            gear_ratio: [50.0, 30.0, 7.0],
            gravity: 9.81,
        }
        .with_link3(&Link3Values { mass: 2.5, inertia: 0.1, com_distance: 0.4 }),
    ];
    for p in params {
        let arm = Arm::new(p).unwrap();
        for _ in 0..200 {
            let (q, qd, qdd) = random_state(&mut rng);
            let (tau_ref, b_ref) = lagrange_inverse_dynamics(&p, q.into(), qd.into(), qdd.into());
            let tau = arm.inverse_dynamics(&q, &qd, &qdd);
            let scale = Vector3::from(tau_ref).abs().max().max(1.0);
            for i in 0..3 {
                assert!(
                    (tau[i] - tau_ref[i]).abs() <= 1e-10 * scale,
                    "tau[{i}]: {} vs {}",
                    tau[i],
                    tau_ref[i]
                );
            }
            let b = arm.mass_matrix(&q);
            assert!((b - b_ref).abs().max() <= 1e-10 * b_ref.abs().max(), "B: {b} vs {b_ref}");
            // C q̇ + g alone (q̈ = 0) must agree too.
            let (n_ref, _) = lagrange_inverse_dynamics(&p, q.into(), qd.into(), [0.0; 3]);
            let n = arm.bias(&q, &qd);
            assert!((n - Vector3::from(n_ref)).abs().max() <= 1e-10 * scale);
        }
    }
}

#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    let mut rng = SmallRng::seed_from_u64(14);
    let arm = Arm::paper();
    for _ in 0..500 {
        let (q, qd, qdd) = random_state(&mut rng);
        let tau = arm.inverse_dynamics(&q, &qd, &qdd);
        let back = arm.forward_dynamics(&q, &qd, &tau).unwrap();
        assert!((back - qdd).abs().max() < 1e-9, "{back} vs {qdd}");
    }
}

#[test]
fn gravity_torque_holds_the_arm_at_rest() {
    let mut rng = SmallRng::seed_from_u64(15);
    for arm in both_arms() {
        for _ in 0..200 {
            let (q, _, _) = random_state(&mut rng);
            let acc = arm.forward_dynamics(&q, &Vector3::zeros(), &arm.gravity(&q)).unwrap();
            assert!(acc.abs().max() < 1e-12, "q̈ = {acc} at {q}");
            // And without support the arm falls: q̈ ≠ 0 wherever g ≠ 0.
            let fall = arm.forward_dynamics(&q, &Vector3::zeros(), &Vector3::zeros()).unwrap();
            assert!(fall.norm() > 1e-6 || arm.gravity(&q).norm() < 1e-6);
        }
    }
}

#[test]
fn gravity_is_the_gradient_of_the_potential() {
    let mut rng = SmallRng::seed_from_u64(16);
    let arm = Arm::paper();
    for _ in 0..100 {
        let (q, _, _) = random_state(&mut rng);
        let g = arm.gravity(&q);
        for i in 0..3 {
            let mut dq = Vector3::zeros();
            dq[i] = 1e-6;
            let fd = (arm.potential_energy(&(q + dq)) - arm.potential_energy(&(q - dq))) / 2e-6;
            assert!((fd - g[i]).abs() < 1e-5, "dV/dq{i} = {fd} vs g = {}", g[i]);
        }
    }
}

#[test]
fn bad_parameters_are_typed_errors_naming_the_field() {
    let cases: [(fn(&mut ArmParams), &str, Option<usize>); 6] = [
        (|p| p.link_mass[1] = -1.0, "arm.link_mass", Some(1)),
        (|p| p.link_mass[0] = 0.0, "arm.link_mass", Some(0)),
        (|p| p.link_inertia[2] = f64::NAN, "arm.link_inertia", Some(2)),
        (|p| p.link_length[0] = 0.0, "arm.link_length", Some(0)),
        (|p| p.com_distance[2] = f64::INFINITY, "arm.com_distance", Some(2)),
        (|p| p.gear_ratio[1] = 0.0, "arm.gear_ratio", Some(1)),
    ];
    for (mutate, field, index) in cases {
        let mut p = ArmParams::paper();
        mutate(&mut p);
        match Arm::new(p) {
            Err(Error::InvalidParameter { field: f, index: i, .. }) => {
                assert_eq!((f, i), (field, index));
            }
            other => panic!("expected an error on {field}, got {other:?}"),
        }
        let msg = Arm::new(p).unwrap_err().to_string();
        assert!(msg.contains(field), "{msg}");
    }
}

#[test]
fn forward_dynamics_rejects_nan_and_names_the_argument() {
    let arm = Arm::paper();
    let ok = Vector3::zeros();
    let nan = Vector3::new(0.0, f64::NAN, 0.0);
    let e = arm.forward_dynamics(&nan, &ok, &ok).unwrap_err();
    assert!(matches!(e, Error::InvalidParameter { field: "q", index: Some(1), .. }), "{e:?}");
    assert!(e.to_string().contains("q[1]"), "{e}");
    assert_eq!(arm.forward_dynamics(&ok, &nan, &ok).unwrap_err().field(), Some("qd"));
    assert_eq!(arm.forward_dynamics(&ok, &ok, &nan).unwrap_err().field(), Some("tau"));
}

#[test]
fn fast_bias_equals_the_christoffel_form() {
    let mut rng = SmallRng::seed_from_u64(17);
    for arm in both_arms() {
        for _ in 0..500 {
            let (q, qd, _) = random_state(&mut rng);
            let (b, n) = arm.dynamics_terms(&q, &qd);
            let reference = arm.coriolis_matrix(&q, &qd) * qd + arm.gravity(&q);
            assert!(
                (n - reference).abs().max() <= 1e-12 * reference.abs().max().max(1.0),
                "{n} vs {reference}"
            );
            assert_eq!(b, arm.mass_matrix(&q));
        }
    }
}

#[test]
fn ldlt_solve_matches_cholesky_and_rejects_non_spd() {
    use rafsmc::core::model::arm::solve_spd3;
    let mut rng = SmallRng::seed_from_u64(18);
    let arm = Arm::paper();
    for _ in 0..500 {
        let (q, _, r) = random_state(&mut rng);
        let b = arm.mass_matrix(&q);
        let x = solve_spd3(&b, &r).unwrap();
        let y = b.cholesky().unwrap().solve(&r);
        assert!((x - y).abs().max() <= 1e-12 * y.abs().max().max(1.0));
        assert!((b * x - r).abs().max() <= 1e-10 * r.abs().max().max(1.0));
    }
    let not_spd = Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    assert!(solve_spd3(&not_spd, &Vector3::new(1.0, 1.0, 1.0)).is_none());
    assert!(solve_spd3(&(Matrix3::identity() * f64::NAN), &Vector3::new(1.0, 1.0, 1.0)).is_none());
}

#[test]
fn agrees_with_pinocchio_aba() {
    // tests/data/pinocchio_aba.json: Pinocchio's articulated-body algorithm on the same arm
    // (scripts/pinocchio_reference.py), 25 random states for each link-3 parameter set.
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/pinocchio_aba.json"))
        .unwrap();
    let data: serde_json::Value = serde_json::from_str(&text).unwrap();
    let v3 = |v: &serde_json::Value| {
        Vector3::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap())
    };
    let mut n = 0;
    let mut worst: f64 = 0.0;
    for c in data["cases"].as_array().unwrap() {
        let p = if c["link3_changed"].as_bool().unwrap() {
            ArmParams::paper_link3_changed()
        } else {
            ArmParams::paper()
        };
        let arm = Arm::new(p).unwrap();
        let qdd = arm.forward_dynamics(&v3(&c["q"]), &v3(&c["qd"]), &v3(&c["tau"])).unwrap();
        let want = v3(&c["qdd"]);
        let err = (qdd - want).abs().max() / want.abs().max().max(1.0);
        // Seen: 2.4e-14 (adjugate solve), 9.8e-15 with LDLᵀ.
        assert!(err <= 1e-12, "{qdd} vs Pinocchio {want}");
        worst = worst.max(err);
        n += 1;
    }
    assert_eq!(n, 50);
    eprintln!("worst relative difference to Pinocchio: {worst:e}");
}
