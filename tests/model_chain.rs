//! The serial-chain model (`rafsmc_core::model::chain`) against physics and against the paper's
//! closed-form arm: the paper's arm written as a URDF equals `Arm::paper()`; on every fixture `M` is
//! symmetric positive definite, `Ṁ − 2C` is skew-symmetric, forward dynamics inverts inverse
//! dynamics (ABA and CRBA + Cholesky), energy is conserved, the Jacobian is the derivative of the
//! tool pose; lanes compute the scalar bits; the chain runs in `f32`.
//! (Pinocchio's answers on real arms: `python/tests/test_urdf.py`.)
use nalgebra::{DMatrix, SVector, Vector3};
use rafsmc::arm::Arm as UrdfArm;
use rafsmc::urdf::UrdfOptions;
use rafsmc_core::lane::Lanes;
use rafsmc_core::model::chain::algorithms::{aba, crba, forward_dynamics_crba, rnea};
use rafsmc_core::model::chain::{Chain, ChainConfig, ChainData};
use rafsmc_core::{Arm, ArmParams, Dynamics};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/urdf");

fn paper_urdf() -> UrdfArm {
    let opts =
        UrdfOptions { gravity: Some([0.0, -9.81, 0.0]), tip: Some("tool".into()), ..Default::default() };
    UrdfArm::from_urdf_with(format!("{FIXTURES}/paper_arm.urdf"), &opts).unwrap()
}

fn spatial_urdf(gravity: Option<[f64; 3]>) -> UrdfArm {
    let opts = UrdfOptions { tip: Some("tool".into()), gravity, armature: Some(vec![0.0, 0.05, 0.0, 0.01]) };
    UrdfArm::from_urdf_with(format!("{FIXTURES}/spatial_arm.urdf"), &opts).unwrap()
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let scale = b.amax().max(1.0);
    (a - b).amax() / scale
}

fn random(rng: &mut SmallRng, n: usize, r: f64) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-r..r)).collect()
}

fn col(v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_column_slice(v.len(), 1, v)
}

#[test]
fn the_paper_arm_as_a_urdf_equals_the_closed_form_model() {
    let urdf = paper_urdf();
    let paper = Arm::paper();
    let chain = Chain::<3>::new(&ArmParams::paper().chain_config().unwrap()).unwrap();
    assert_eq!(urdf.dof(), 3);
    assert_eq!(urdf.root_and_tip(), ("base", "tool"));
    let mut rng = SmallRng::seed_from_u64(7);
    let mut worst = 0.0_f64;
    for _ in 0..200 {
        let q = random(&mut rng, 3, 3.0);
        let qd = random(&mut rng, 3, 3.0);
        let (qv, qdv) = (Vector3::from_column_slice(&q), Vector3::from_column_slice(&qd));
        let b = DMatrix::from_column_slice(3, 3, paper.mass_matrix(&qv).as_slice());
        let c = DMatrix::from_column_slice(3, 3, paper.coriolis_matrix(&qv, &qdv).as_slice());
        let g = col(paper.gravity(&qv).as_slice());
        for (m, cc, gg) in [
            (
                urdf.mass_matrix(&q).unwrap(),
                urdf.coriolis_matrix(&q, &qd).unwrap(),
                col(urdf.gravity(&q).unwrap().as_slice()),
            ),
            (
                DMatrix::from_column_slice(3, 3, chain.mass_matrix(&qv).as_slice()),
                DMatrix::from_column_slice(3, 3, chain.coriolis_matrix(&qv, &qdv).as_slice()),
                col(chain.gravity(&qv).as_slice()),
            ),
        ] {
            worst = worst.max(rel(&m, &b)).max(rel(&cc, &c)).max(rel(&gg, &g));
        }
    }
    assert!(worst <= 1e-12, "B, C, g of the URDF arm differ from Arm::paper() by {worst:e}");
    // The tool is the end of link 3: at q = 0, three 1 m links along x.
    let tool = urdf.tool_pose(&[0.0; 3]).unwrap();
    assert!((tool.pos[0] - 3.0).abs() < 1e-15 && tool.pos[1].abs() < 1e-15);
}

/// `Ṁ − 2C` skew-symmetric, with `Ṁ = dM/dt` along `q̇` by central differences.
fn check_identities(arm: &UrdfArm, seed: u64) {
    let n = arm.dof();
    let mut rng = SmallRng::seed_from_u64(seed);
    for _ in 0..50 {
        let q = random(&mut rng, n, 2.0);
        let qd = random(&mut rng, n, 2.0);
        let qdd = random(&mut rng, n, 3.0);
        let m = arm.mass_matrix(&q).unwrap();
        assert_eq!(m, m.transpose(), "M is symmetric by construction");
        assert!(m.clone().cholesky().is_some(), "M positive definite at {q:?}");
        let h = 1e-6;
        let step = |s: f64| q.iter().zip(&qd).map(|(a, b)| a + s * h * b).collect::<Vec<_>>();
        let mdot = (arm.mass_matrix(&step(1.0)).unwrap() - arm.mass_matrix(&step(-1.0)).unwrap()) / (2.0 * h);
        let c = arm.coriolis_matrix(&q, &qd).unwrap();
        let s = &mdot - 2.0 * &c;
        let skew = (&s + s.transpose()).amax() / mdot.amax().max(1.0);
        assert!(skew < 1e-7, "Ṁ − 2C not skew-symmetric: {skew:e}");
        // C q̇ + g is RNEA's bias; M q̈ + bias is RNEA.
        let bias = arm.bias(&q, &qd).unwrap();
        let g = arm.gravity(&q).unwrap();
        let cqd = &c * col(&qd);
        assert!(rel(&(cqd + col(g.as_slice())), &col(bias.as_slice())) < 1e-12);
        let tau = arm.inverse_dynamics(&q, &qd, &qdd).unwrap();
        assert!(rel(&col(tau.as_slice()), &(&m * col(&qdd) + col(bias.as_slice()))) < 1e-12);
        // Forward dynamics inverts it.
        let back = arm.forward_dynamics(&q, &qd, tau.as_slice()).unwrap();
        assert!(rel(&col(back.as_slice()), &col(&qdd)) < 1e-10, "FD(ID(a)) = {back:?} vs {qdd:?}");
        // The Jacobian is the derivative of the tool pose.
        let j = arm.jacobian(&q).unwrap();
        let mut dir = vec![0.0; n];
        dir[rng.random_range(0..n)] = 1.0;
        let qp: Vec<f64> = q.iter().zip(&dir).map(|(a, b)| a + h * b).collect();
        let qm: Vec<f64> = q.iter().zip(&dir).map(|(a, b)| a - h * b).collect();
        let (tp, tm) = (arm.tool_pose(&qp).unwrap(), arm.tool_pose(&qm).unwrap());
        let jv = &j * col(&dir);
        for r in 0..3 {
            let v = (tp.pos[r] - tm.pos[r]) / (2.0 * h);
            assert!((jv[r] - v).abs() < 1e-7, "linear row {r}: {} vs {v}", jv[r]);
        }
        // ω× = Ṙ Rᵀ.
        let t0 = arm.tool_pose(&q).unwrap();
        let rd = |i: usize, k: usize| (tp.rot[i][k] - tm.rot[i][k]) / (2.0 * h);
        let w = |i: usize, l: usize| (0..3).map(|k| rd(i, k) * t0.rot[l][k]).sum::<f64>();
        let omega = [w(2, 1), w(0, 2), w(1, 0)];
        for r in 0..3 {
            assert!((jv[r + 3] - omega[r]).abs() < 1e-7, "angular row {r}: {} vs {}", jv[r + 3], omega[r]);
        }
    }
}

#[test]
fn physical_identities_hold_on_the_paper_arm_urdf() {
    check_identities(&paper_urdf(), 1);
}

#[test]
fn physical_identities_hold_on_the_spatial_test_arm() {
    check_identities(&spatial_urdf(None), 2);
}

/// RK4 on `q̈ = FD(q, q̇, 0)`, gravity off: the energy stays put.
fn energy_drift(arm: &UrdfArm, seed: u64) -> f64 {
    let n = arm.dof();
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut q = random(&mut rng, n, 1.0);
    let mut qd = random(&mut rng, n, 1.0);
    let zero = vec![0.0; n];
    let e0 = arm.energy(&q, &qd).unwrap();
    let f = |q: &[f64], qd: &[f64]| arm.forward_dynamics(q, qd, &zero).unwrap().as_slice().to_vec();
    let dt = 2e-4;
    let add = |a: &[f64], b: &[f64], k: f64| a.iter().zip(b).map(|(x, y)| x + k * y).collect::<Vec<_>>();
    for _ in 0..5000 {
        let k1v = f(&q, &qd);
        let k1q = qd.clone();
        let (q2, v2) = (add(&q, &k1q, dt / 2.0), add(&qd, &k1v, dt / 2.0));
        let k2v = f(&q2, &v2);
        let (q3, v3) = (add(&q, &v2, dt / 2.0), add(&qd, &k2v, dt / 2.0));
        let k3v = f(&q3, &v3);
        let (q4, v4) = (add(&q, &v3, dt), add(&qd, &k3v, dt));
        let k4v = f(&q4, &v4);
        for i in 0..n {
            q[i] += dt / 6.0 * (k1q[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            qd[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
    }
    let e1 = arm.energy(&q, &qd).unwrap();
    assert_eq!(e0.1, 0.0, "no gravity, no potential energy");
    ((e1.0 + e1.1) - (e0.0 + e0.1)).abs() / e0.0
}

#[test]
fn energy_is_conserved_for_one_second_without_gravity() {
    let paper = {
        let opts = UrdfOptions { gravity: Some([0.0; 3]), ..Default::default() };
        UrdfArm::from_urdf_with(format!("{FIXTURES}/paper_arm.urdf"), &opts).unwrap()
    };
    for (arm, seed) in [(paper, 3), (spatial_urdf(Some([0.0; 3])), 4)] {
        let drift = energy_drift(&arm, seed);
        assert!(drift < 1e-9, "{}: relative energy drift {drift:e} over 1 s", arm.robot_name());
    }
}

#[test]
fn armature_adds_to_the_diagonal_only() {
    let with = spatial_urdf(None);
    let opts = UrdfOptions { tip: Some("tool".into()), ..Default::default() };
    let without = UrdfArm::from_urdf_with(format!("{FIXTURES}/spatial_arm.urdf"), &opts).unwrap();
    let q = [0.3, -0.4, 0.1, 0.2];
    let d = with.mass_matrix(&q).unwrap() - without.mass_matrix(&q).unwrap();
    let expected = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![0.0, 0.05, 0.0, 0.01]));
    assert!((d - expected).amax() < 1e-15);
}

fn spatial_config() -> ChainConfig<4> {
    let arm = spatial_urdf(None);
    let c = arm.joint_configs();
    ChainConfig {
        joints: core::array::from_fn(|i| c[i]),
        tool: arm.urdf().tool,
        gravity: arm.gravity_vector(),
    }
}

#[test]
fn aba_and_crba_cholesky_agree() {
    let chain = Chain::<4>::new(&spatial_config()).unwrap();
    let mut data = ChainData::new();
    let mut rng = SmallRng::seed_from_u64(5);
    for _ in 0..100 {
        let q: [f64; 4] = core::array::from_fn(|_| rng.random_range(-3.0..3.0));
        let qd: [f64; 4] = core::array::from_fn(|_| rng.random_range(-3.0..3.0));
        let tau: [f64; 4] = core::array::from_fn(|_| rng.random_range(-50.0..50.0));
        let a = aba(&chain, &mut data, &q, &qd, &tau);
        let b = forward_dynamics_crba(&chain, &mut data, &q, &qd, &tau);
        let back = rnea(&chain, &mut data, &q, &qd, &a);
        for i in 0..4 {
            assert!((a[i] - b[i]).abs() <= 1e-10 * b[i].abs().max(1.0), "joint {i}: {} vs {}", a[i], b[i]);
            assert!((back[i] - tau[i]).abs() <= 1e-10 * tau[i].abs().max(1.0));
        }
    }
}

#[test]
fn lanes_compute_the_scalar_bits() {
    let config = spatial_config();
    let scalar = Chain::<4>::new(&config).unwrap();
    let lanes = Chain::<4, Lanes<4>>::new(&config).unwrap();
    let mut rng = SmallRng::seed_from_u64(6);
    let draw = |rng: &mut SmallRng| -> [[f64; 4]; 4] {
        core::array::from_fn(|_| core::array::from_fn(|_| rng.random_range(-2.0..2.0)))
    };
    let (q, qd, x) = (draw(&mut rng), draw(&mut rng), draw(&mut rng));
    let lq: [Lanes<4>; 4] = core::array::from_fn(|i| Lanes(q[i]));
    let lqd: [Lanes<4>; 4] = core::array::from_fn(|i| Lanes(qd[i]));
    let lx: [Lanes<4>; 4] = core::array::from_fn(|i| Lanes(x[i]));
    let mut ld = ChainData::new();
    let tau = rnea(&lanes, &mut ld, &lq, &lqd, &lx);
    let m = crba(&lanes, &mut ld, &lq);
    let acc = aba(&lanes, &mut ld, &lq, &lqd, &lx);
    let mut sd = ChainData::new();
    for l in 0..4 {
        let sq: [f64; 4] = core::array::from_fn(|i| q[i][l]);
        let sqd: [f64; 4] = core::array::from_fn(|i| qd[i][l]);
        let sx: [f64; 4] = core::array::from_fn(|i| x[i][l]);
        let st = rnea(&scalar, &mut sd, &sq, &sqd, &sx);
        let sm = crba(&scalar, &mut sd, &sq);
        let sa = aba(&scalar, &mut sd, &sq, &sqd, &sx);
        for i in 0..4 {
            assert_eq!(tau[i].0[l].to_bits(), st[i].to_bits());
            assert_eq!(acc[i].0[l].to_bits(), sa[i].to_bits());
            for j in 0..4 {
                assert_eq!(m[i][j].0[l].to_bits(), sm[i][j].to_bits());
            }
        }
    }
}

#[test]
fn the_chain_runs_in_f32() {
    let config = spatial_config();
    let c64 = Chain::<4>::new(&config).unwrap();
    let c32 = Chain::<4, f32>::new(&config).unwrap();
    let q = SVector::<f64, 4>::from([0.3, -0.7, 0.1, 1.2]);
    let qd = SVector::<f64, 4>::from([0.5, 0.2, -0.1, 0.9]);
    let (q32, qd32) = (q.map(|x| x as f32), qd.map(|x| x as f32));
    let m64 = c64.mass_matrix(&q);
    let m32 = c32.mass_matrix(&q32).map(|x| x as f64);
    assert!((m64 - m32).amax() / m64.amax() < 1e-5);
    let b64 = c64.bias(&q, &qd);
    let b32 = c32.bias(&q32, &qd32).map(|x| x as f64);
    assert!((b64 - b32).amax() / b64.amax() < 1e-5);
    let a32 = c32.forward_dynamics(&q32, &qd32, &SVector::<f32, 4>::zeros()).unwrap();
    let a64 = c64.forward_dynamics(&q, &qd, &SVector::zeros()).unwrap();
    assert!((a64 - a32.map(|x| x as f64)).amax() / a64.amax() < 1e-4);
}

#[test]
fn the_dynamics_trait_is_the_chain() {
    let chain = Chain::<3>::new(&ArmParams::paper().chain_config().unwrap()).unwrap();
    fn via_trait<D: Dynamics<3>>(d: &D, q: &Vector3<f64>) -> nalgebra::Matrix3<f64> {
        d.mass_matrix(q)
    }
    let q = Vector3::new(0.2, -0.3, 0.5);
    assert_eq!(via_trait(&chain, &q), chain.mass_matrix(&q));
    assert!((via_trait(&chain, &q) - via_trait(&Arm::paper(), &q)).amax() < 1e-12);
    // Bad input is an error naming the argument, never NaN.
    let err = Dynamics::forward_dynamics(&chain, &Vector3::new(f64::NAN, 0.0, 0.0), &q, &q).unwrap_err();
    assert_eq!(err.to_string(), "invalid q[0] = NaN: must be finite");
}
