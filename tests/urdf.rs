//! The URDF importer (`rafsmc::urdf`, `rafsmc::arm::Arm`): what it reads from our own fixtures,
//! how it lumps links off the chain, and an error naming the file, the line and the link or joint
//! for every kind of bad input.
use rafsmc::arm::Arm;
use rafsmc::urdf::UrdfOptions;
use rafsmc_core::model::chain::JointKind;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/urdf");

fn spatial(tip: Option<&str>) -> Result<Arm, rafsmc::Error> {
    let opts = UrdfOptions { tip: tip.map(String::from), ..Default::default() };
    Arm::from_urdf_with(format!("{FIXTURES}/spatial_arm.urdf"), &opts)
}

#[test]
fn the_spatial_fixture_reads_as_written() {
    let arm = spatial(Some("tool")).unwrap();
    assert_eq!(arm.robot_name(), "spatial_test_arm");
    assert_eq!(arm.root_and_tip(), ("world", "tool"));
    let names: Vec<&str> = arm.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["yaw", "pitch", "slide", "wrist"]);
    let kinds: Vec<JointKind> = arm.joints().iter().map(|j| j.kind).collect();
    assert_eq!(kinds, [JointKind::Revolute, JointKind::Revolute, JointKind::Prismatic, JointKind::Revolute]);
    assert_eq!(arm.joints()[3].urdf_type, "continuous");
    // Axes are normalised; negative and oblique directions kept.
    assert_eq!(arm.joints()[0].axis, [0.0, 0.0, -1.0]);
    let a = arm.joints()[1].axis;
    let n = (0.3f64 * 0.3 + 0.8 * 0.8 + 0.2 * 0.2).sqrt();
    assert!((a[0] - 0.3 / n).abs() < 1e-16 && (a[1] + 0.8 / n).abs() < 1e-16);
    let yaw = &arm.joints()[0];
    assert_eq!(
        (yaw.limits.lower, yaw.limits.upper, yaw.limits.effort, yaw.limits.velocity),
        (-2.9, 2.9, 150.0, 2.1)
    );
    assert_eq!((yaw.damping, yaw.friction), (0.7, 1.5));
    assert_eq!((arm.joints()[2].damping, arm.joints()[2].friction), (12.0, 0.0));
    let wrist = &arm.joints()[3];
    assert_eq!((wrist.limits.lower, wrist.limits.upper), (f64::NEG_INFINITY, f64::INFINITY));
    // Lumping: the base (fixed to the world) is ground; the camera joins the forearm, the finger
    // and the tool join the hand, the elbow housing joins the upper arm.
    let configs = arm.joint_configs();
    let masses: Vec<f64> = configs.iter().map(|c| c.inertial.mass).collect();
    assert_eq!(masses, [3.2, 2.5 + 0.6, 1.4 + 0.25, 0.8 + 0.05]);
    let body = |name: &str| arm.links().iter().find(|l| l.name == name).unwrap().body;
    assert_eq!(body("base"), None);
    assert_eq!(body("camera"), Some(2));
    assert_eq!(body("finger_link"), Some(3));
    assert_eq!(body("tool"), Some(3));
    assert_eq!(arm.urdf().body_links[3], ["hand", "finger_link", "tool"]);
    // Every link has a pose; the world is the identity.
    let fk = arm.forward_kinematics(&[0.1, 0.2, 0.05, -0.3]).unwrap();
    assert_eq!(fk.len(), 10);
    assert_eq!(fk[0].name, "world");
    assert_eq!(fk[0].pose, rafsmc_core::model::chain::Pose::IDENTITY);
    let tool = fk.iter().find(|l| l.name == "tool").unwrap();
    let direct = arm.tool_pose(&[0.1, 0.2, 0.05, -0.3]).unwrap();
    let (a, b) = (tool.pose.matrix(), direct.matrix());
    assert!((0..16).all(|k| (a[k / 4][k % 4] - b[k / 4][k % 4]).abs() < 1e-15), "{a:?} vs {b:?}");
}

#[test]
fn the_default_tip_ends_where_the_moving_joints_end() {
    // The paper arm: the tool hangs off link 3 by a fixed joint, the rotors too.
    let arm = Arm::from_urdf(format!("{FIXTURES}/paper_arm.urdf")).unwrap();
    assert_eq!(arm.root_and_tip(), ("base", "link3"));
    // With the tool lumped in: the same dynamics, the tool frame 1 m further.
    let tool = Arm::from_urdf_with(
        format!("{FIXTURES}/paper_arm.urdf"),
        &UrdfOptions { tip: Some("tool".into()), ..Default::default() },
    )
    .unwrap();
    let q = [0.3, 0.2, -0.1];
    assert_eq!(arm.mass_matrix(&q).unwrap(), tool.mass_matrix(&q).unwrap());
    let d = tool.tool_pose(&q).unwrap().pos[0] - arm.tool_pose(&q).unwrap().pos[0];
    assert!((d - (0.4f64).cos()).abs() < 1e-15);
}

fn err_of(r: Result<Arm, rafsmc::Error>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

fn text_err(urdf: &str) -> String {
    err_of(Arm::from_urdf_str(urdf))
}

fn text_err_with(urdf: &str, opts: UrdfOptions) -> String {
    err_of(Arm::from_urdf_str_with(urdf, &opts))
}

const BOX: &str = r#"<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

/// A robot of links `l0 … ln` joined in a row by revolute joints `j1 … jn` about z, each link a
/// 1 kg box, with `extra` before `</robot>`.
fn row(n: usize, extra: &str) -> String {
    let mut s = String::from("<robot name=\"row\">\n<link name=\"l0\"/>\n");
    for i in 1..=n {
        s += &format!(
            "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 0 1\"/></joint>\n<link name=\"l{i}\">{BOX}</link>\n",
            i - 1
        );
    }
    s + extra + "</robot>\n"
}

#[test]
fn the_moving_joints_that_branch_need_a_tip() {
    let fingers = row(
        2,
        &format!(
            "<joint name=\"f1\" type=\"prismatic\"><parent link=\"l2\"/><child link=\"left\"/><axis xyz=\"0 1 0\"/></joint><link name=\"left\">{BOX}</link>\n\
             <joint name=\"f2\" type=\"prismatic\"><parent link=\"l2\"/><child link=\"right\"/><axis xyz=\"0 -1 0\"/><mimic joint=\"f1\"/></joint><link name=\"right\">{BOX}</link>\n"
        ),
    );
    let e = text_err(&fingers);
    assert!(e.contains("do not form one chain") && e.contains("left, right"), "{e}");
    // With the tip above the fingers they are lumped, the mimic joint with them.
    let arm =
        Arm::from_urdf_str_with(&fingers, &UrdfOptions { tip: Some("l2".into()), ..Default::default() })
            .unwrap();
    assert_eq!(arm.dof(), 2);
    assert_eq!(arm.joint_configs()[1].inertial.mass, 3.0);
    // A tip on a finger puts the mimic joint on the chain.
    let e = text_err_with(&fingers, UrdfOptions { tip: Some("right".into()), ..Default::default() });
    assert!(e.contains("joint \"f2\" on the chain is a <mimic> joint"), "{e}");
}

#[test]
fn every_bad_input_is_an_error_naming_where_and_what() {
    let cases: Vec<(String, &str)> = vec![
        ("<robot name=\"r\"><link name=\"a\"></robot>".into(), "<text>:1:"),
        ("<robot name=\"r\"><link name=\"a\"></robot>".into(), "malformed XML"),
        ("<robt name=\"r\"><link name=\"a\"/></robt>".into(), "the root element is <robt>, not <robot>"),
        ("<robot><link name=\"a\"/></robot>".into(), "<robot> has no name"),
        (row(1, "").replace("parent link=\"l0\"", "parent link=\"nope\""), "joint \"j1\": parent link \"nope\" does not exist"),
        (row(1, "").replace("child link=\"l1\"", "child link=\"gone\""), "joint \"j1\": child link \"gone\" does not exist"),
        (
            row(2, "<joint name=\"again\" type=\"fixed\"><parent link=\"l0\"/><child link=\"l2\"/></joint>"),
            "link \"l2\" has two parents: joints \"j2\" and \"again\"",
        ),
        (
            format!("<robot name=\"c\"><link name=\"a\">{BOX}</link><link name=\"b\">{BOX}</link><joint name=\"ab\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint><joint name=\"ba\" type=\"revolute\"><parent link=\"b\"/><child link=\"a\"/></joint></robot>"),
            "the joints form a cycle",
        ),
        (
            row(1, &format!("<link name=\"x\">{BOX}</link><link name=\"y\">{BOX}</link><joint name=\"xy\" type=\"fixed\"><parent link=\"x\"/><child link=\"y\"/></joint><joint name=\"yx\" type=\"fixed\"><parent link=\"y\"/><child link=\"x\"/></joint>")),
            "link \"x\" is on a cycle of joints, not below the root \"l0\"",
        ),
        (row(1, "").replace("type=\"revolute\"", "type=\"floating\""), "joint \"j1\" is floating: rafsmc models fixed-base arms"),
        (row(1, "").replace("type=\"revolute\"", "type=\"planar\""), "joint \"j1\" is planar"),
        (row(1, "").replace("type=\"revolute\"", "type=\"ball\""), "joint \"j1\" has type \"ball\": expected one of"),
        (row(9, ""), "has 9 moving joints: at most 8 are supported"),
        (row(1, "").replace("xyz=\"0 0 0.1\"", "xyz=\"0 nan 0.1\""), "joint \"j1\" origin xyz: NaN is not a finite number"),
        (row(1, "").replace("xyz=\"0 0 0.1\"", "xyz=\"0 inf 0.1\""), "joint \"j1\" origin xyz: inf is not a finite number"),
        (row(1, "").replace("xyz=\"0 0 0.1\"", "xyz=\"0 0.1\""), "joint \"j1\" origin xyz: expected 3 numbers, found 2"),
        (row(1, "").replace("xyz=\"0 0 0.1\"", "xyz=\"0 zero 0.1\""), "\"zero\" is not a number"),
        (row(1, "").replace("axis xyz=\"0 0 1\"", "axis xyz=\"0 0 0\""), "joint \"j1\": axis [0.0, 0.0, 0.0] has zero length"),
        (row(1, "").replace("mass value=\"1\"", "mass value=\"-2\""), "link \"l1\": mass -2 is negative"),
        (row(1, "").replace("ixx=\"0.01\"", "ixx=\"-0.01\""), "link \"l1\": inertia (ixx -0.01"),
        (row(1, "").replace("ixx=\"0.01\"", "ixx=\"-0.01\""), "must be positive semidefinite"),
        (row(1, "").replace("izz=\"0.01\"", "izz=\"0.05\""), "breaks the triangle inequality"),
        (row(1, "").replace("ixy=\"0\"", "ixy=\"0.02\""), "must be positive semidefinite"),
        (row(1, "").replace("<mass value=\"1\"/>", ""), "link \"l1\": <inertial> has no <mass>"),
        (row(2, "").replace(&format!("<link name=\"l2\">{BOX}</link>"), "<link name=\"l2\"/>"), "the mass matrix is singular at q = 0"),
        (row(2, "").replace(&format!("<link name=\"l2\">{BOX}</link>"), "<link name=\"l2\"/>"), "links without inertia: l2"),
        (
            row(2, "").replace(&format!("<link name=\"l2\">{BOX}</link>"), "<link name=\"l2\"><inertial><mass value=\"1\"/><inertia ixx=\"0\" iyy=\"0\" izz=\"0\"/></inertial></link>"),
            "links without inertia: l2",
        ),
        (
            "<robot name=\"x\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\"><xacro:property name=\"a\" value=\"1\"/><link name=\"l\"/></robot>".into(),
            "this is xacro text, not URDF: expand it first",
        ),
        ("<robot name=\"x\"><xacro:macro name=\"m\"/><link name=\"l\"/></robot>".into(), "this is xacro text"),
        (row(1, "").replace("0 0 0.1", "0 0 ${l}"), "this is xacro text"),
        ("<robot name=\"x\"><link name=\"only\"/></robot>".into(), "robot \"x\" has no moving joint"),
        (row(1, "").replace("<link name=\"l1\">", "<link name=\"l0\">"), "link \"l0\" is defined twice"),
    ];
    for (urdf, expected) in &cases {
        let e = text_err(urdf);
        assert!(e.contains(expected), "expected {expected:?} in {e:?}");
        assert!(e.starts_with("<text>"), "{e}");
    }
    // Lines and columns point at the value.
    let bad = row(1, "").replace("xyz=\"0 0 0.1\"", "xyz=\"0 nan 0.1\"");
    let e = text_err(&bad);
    assert!(e.starts_with("<text>:3:"), "{e}");
    // Options: a tip that is not a link, a tip at the root, a wrong armature, bad gravity.
    let r = row(2, "");
    let e = text_err_with(&r, UrdfOptions { tip: Some("hand".into()), ..Default::default() });
    assert!(e.contains("tip \"hand\" is not a link of robot \"row\"; links: l0, l1, l2"), "{e}");
    let e = text_err_with(&r, UrdfOptions { tip: Some("l0".into()), ..Default::default() });
    assert!(e.contains("tip \"l0\" is the root link"), "{e}");
    let e = text_err_with(&r, UrdfOptions { armature: Some(vec![0.1]), ..Default::default() });
    assert_eq!(e, "size mismatch in armature: expected 2, found 1");
    let e = text_err_with(&r, UrdfOptions { armature: Some(vec![0.1, -1.0]), ..Default::default() });
    assert_eq!(e, "invalid armature[1] = -1: must be finite and >= 0");
    let e = text_err_with(&r, UrdfOptions { gravity: Some([0.0, f64::NAN, 0.0]), ..Default::default() });
    assert_eq!(e, "invalid gravity[1] = NaN: must be finite");
    // Files: the path is named.
    let e = err_of(Arm::from_urdf("/nonexistent/arm.urdf"));
    assert!(e.starts_with("/nonexistent/arm.urdf"), "{e}");
    // Wrong-length inputs name the argument.
    let arm = Arm::from_urdf_str(&r).unwrap();
    assert_eq!(
        arm.mass_matrix(&[0.0; 3]).unwrap_err().to_string(),
        "size mismatch in q: expected 2, found 3"
    );
    assert_eq!(
        arm.inverse_dynamics(&[0.0; 2], &[0.0; 2], &[0.0]).unwrap_err().to_string(),
        "size mismatch in qdd: expected 2, found 1"
    );
    assert_eq!(
        arm.forward_dynamics(&[0.0; 2], &[f64::INFINITY, 0.0], &[0.0; 2]).unwrap_err().to_string(),
        "invalid qd[0] = inf: must be finite"
    );
}

#[test]
fn unknown_elements_attributes_and_meshes_are_ignored() {
    let r = row(
        2,
        "<gazebo reference=\"l1\"><mu1>0.2</mu1></gazebo><transmission name=\"t\"><joint name=\"j1\"/></transmission>",
    )
    .replace("<robot name=\"row\">", "<robot name=\"row\" xmlns:drake=\"http://drake.mit.edu\">")
    .replace(
        "<link name=\"l1\">",
        "<link name=\"l1\" drake:extra=\"1\"><visual><geometry><mesh filename=\"package://nowhere/mesh.stl\"/></geometry></visual><drake:proximity_properties/>",
    )
    .replace("<axis xyz=\"0 0 1\"/></joint>", "<axis xyz=\"0 0 1\"/><dynamics damping=\"0.5\" spring_stiffness=\"3\"/><safety_controller k_velocity=\"1\"/></joint>");
    let arm = Arm::from_urdf_str(&r).unwrap();
    assert_eq!(arm.dof(), 2);
    assert_eq!(arm.joints()[0].damping, 0.5);
    // A joint without <axis> turns about x (the URDF default); without <origin> it sits at the parent's origin.
    let no_axis = row(1, "").replace("<axis xyz=\"0 0 1\"/>", "").replace("<origin xyz=\"0 0 0.1\"/>", "");
    let arm = Arm::from_urdf_str(&no_axis).unwrap();
    assert_eq!(arm.joints()[0].axis, [1.0, 0.0, 0.0]);
    assert_eq!(arm.tool_pose(&[0.0]).unwrap().pos, [0.0; 3]);
}
