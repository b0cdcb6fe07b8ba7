//! Unit tests of the URDF importer: every error message, and the merging of fixed and locked
//! links against composite inertias worked out by hand.

use super::*;

/// An arm with a fixed flange between its two revolute joints, a fixed sensor off the chain, a
/// two-finger gripper beyond the tip flange and an independent turntable on the base.
const ARM: &str = r#"<?xml version="1.0"?>
<robot name="Test Arm">
  <link name="world"/>
  <link name="base_link"><inertial><mass value="7"/>
    <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l1"><inertial><origin xyz="0.1 0 0"/><mass value="2"/>
    <inertia ixx="0.01" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="flange1"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>
    <inertia ixx="0.004" iyy="0.005" izz="0.006" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0 0 0.25" rpy="0 0 1.5707963267948966"/><mass value="1.5"/>
    <inertia ixx="0.1" iyy="0.2" izz="0.3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="sensor"><inertial><mass value="0.5"/>
    <inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tool_flange"/>
  <link name="finger_l"><inertial><mass value="0.1"/>
    <inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="finger_r"><inertial><mass value="0.1"/>
    <inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="turntable"><inertial><mass value="3"/>
    <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="world_joint" type="fixed"><parent link="world"/><child link="base_link"/></joint>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="l1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="80" velocity="2"/></joint>
  <joint name="flange_joint" type="fixed"><parent link="l1"/><child link="flange1"/>
    <origin xyz="0 0 0.5" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="sensor_mount" type="fixed"><parent link="l1"/><child link="sensor"/>
    <origin xyz="0 0.4 0"/></joint>
  <joint name="j-2" type="continuous"><parent link="flange1"/><child link="l2"/>
    <origin xyz="0.3 0 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 2"/>
    <limit effort="40" velocity="3"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="l2"/><child link="tool_flange"/>
    <origin xyz="0 0 0.1" rpy="0 0 -0.7853981633974483"/></joint>
  <joint name="finger_joint_l" type="prismatic"><parent link="tool_flange"/><child link="finger_l"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/></joint>
  <joint name="finger_joint_r" type="prismatic"><parent link="tool_flange"/><child link="finger_r"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/></joint>
  <joint name="turntable_joint" type="continuous"><parent link="base_link"/><child link="turntable"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>
</robot>
"#;

fn src(text: &str) -> UrdfSource<'_> {
    UrdfSource::Text {
        text,
        name: "arm.urdf",
    }
}

fn finger_locks(value: f64) -> Vec<(String, f64)> {
    vec![
        ("finger_joint_l".to_string(), value),
        ("finger_joint_r".to_string(), value),
    ]
}

fn import_arm(
    locks: &[(String, f64)],
    options: &ImportOptions,
) -> Result<ModelFile, UrdfImportError> {
    import(src(ARM), "base_link", "tool_flange", locks, options)
}

fn err(result: Result<ModelFile, UrdfImportError>) -> String {
    match result {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

fn value(s: &SScalar) -> f64 {
    match s.get_ref() {
        Scalar::Float(x) => *x,
        Scalar::Int(i) => *i as f64,
        Scalar::Expr(e) => panic!("expression {e}"),
    }
}

fn values(v: &Option<Spanned<Vec<SScalar>>>) -> Vec<f64> {
    v.as_ref()
        .map(|v| v.get_ref().iter().map(value).collect())
        .unwrap_or_default()
}

/// (mass, com, [ixx, iyy, izz, ixy, ixz, iyz]) of joint `k`'s link.
fn link_numbers(model: &ModelFile, k: usize) -> (f64, Vec<f64>, [f64; 6]) {
    let link = model.joints[k].get_ref().link.get_ref();
    let i = link.inertia.as_ref().expect("inertia").get_ref();
    let g = |s: &Option<SScalar>| value(s.as_ref().expect("entry"));
    (
        value(link.mass.as_ref().expect("mass")),
        values(&link.com),
        [
            g(&i.ixx),
            g(&i.iyy),
            g(&i.izz),
            g(&i.ixy),
            g(&i.ixz),
            g(&i.iyz),
        ],
    )
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-15 * (1.0 + b.abs())
}

fn assert_all_close(actual: &[f64], expected: &[f64]) {
    assert_eq!(actual.len(), expected.len());
    for (a, e) in actual.iter().zip(expected) {
        assert!(close(*a, *e), "{actual:?} vs {expected:?}");
    }
}

#[test]
fn fixed_flange_and_sensor_merge_into_the_first_link() {
    let model = import_arm(&finger_locks(0.0), &ImportOptions::default()).expect("import");
    // In l1's frame: l1 (m 2 at (0.1, 0, 0), diag(0.01, 0.02, 0.03)); flange (m 1, its com
    // (0.2, 0, 0) turned 90° about z and raised 0.5: (0, 0.2, 0.5); diag(0.004, 0.005, 0.006)
    // turned: diag(0.005, 0.004, 0.006)); sensor (m 0.5 at (0, 0.4, 0)).
    // Total 3.5, com = (0.2, 0.2 + 0.2, 0.5) / 3.5 = (2/35, 4/35, 5/35).
    // About the origin each point mass contributes m(|c|²E − ccᵀ):
    //   l1: 2·diag(0, 0.01, 0.01); flange: 1·[[0.29, 0, 0], [0, 0.25, −0.1], [0, −0.1, 0.04]];
    //   sensor: 0.5·diag(0.16, 0, 0.16);
    // minus the total mass at the com: 3.5·(|c|²E − ccᵀ) with c = (2, 4, 5)/35, i.e.
    //   (1/350)·[[41, −8, −10], [−8, 29, −20], [−10, −20, 20]].
    let (m, com, i) = link_numbers(&model, 0);
    assert!(close(m, 3.5));
    assert_all_close(&com, &[2.0 / 35.0, 4.0 / 35.0, 5.0 / 35.0]);
    let expected = [
        0.01 + 0.005 + 0.29 + 0.08 - 41.0 / 350.0,
        0.02 + 0.004 + 0.02 + 0.25 - 29.0 / 350.0,
        0.03 + 0.006 + 0.02 + 0.04 + 0.08 - 20.0 / 350.0,
        8.0 / 350.0,
        10.0 / 350.0,
        -0.1 + 20.0 / 350.0,
    ];
    assert_all_close(&i, &expected);
}

#[test]
fn fixed_transform_is_composed_into_the_next_origin() {
    let model = import_arm(&finger_locks(0.0), &ImportOptions::default()).expect("import");
    let j1 = model.joints[0].get_ref();
    let o1 = j1.origin.as_ref().expect("origin").get_ref();
    // Unmodified origins are copied as written.
    assert_eq!(values(&o1.xyz), [0.0, 0.0, 0.333]);
    assert_eq!(values(&o1.rpy), [0.0, 0.0, 0.0]);
    let j2 = model.joints[1].get_ref();
    assert_eq!(j2.name.get_ref(), "j_2");
    assert_eq!(j2.kind.get_ref(), "revolute");
    // Flange (0, 0, 0.5; yaw 90°) then (0.3, 0, 0; roll −90°): origin (0, 0.3, 0.5) and
    // R = Rz(90°)·Rx(−90°), whose rpy is (−90°, 0, 90°).
    let o2 = j2.origin.as_ref().expect("origin").get_ref();
    assert_all_close(&values(&o2.xyz), &[0.0, 0.3, 0.5]);
    let half_pi = std::f64::consts::FRAC_PI_2;
    assert_all_close(&values(&o2.rpy), &[-half_pi, 0.0, half_pi]);
    // The axis "0 0 2" is normalized.
    assert_eq!(values(&j2.axis), [0.0, 0.0, 1.0]);
    // Continuous: no position limits, velocity and effort kept.
    let lim = j2.limits.as_ref().expect("limits").get_ref();
    assert!(lim.lower.is_none() && lim.upper.is_none());
    assert_eq!(value(lim.velocity.as_ref().expect("velocity")), 3.0);
    let lim1 = j1.limits.as_ref().expect("limits").get_ref();
    assert_eq!(value(lim1.lower.as_ref().expect("lower")), -2.5);
    assert_eq!(value(lim1.effort.as_ref().expect("effort")), 80.0);
}

#[test]
fn tip_becomes_the_tool_frame_and_gripper_folds_into_the_last_link() {
    let model = import_arm(&finger_locks(0.0), &ImportOptions::default()).expect("import");
    assert_eq!(model.frames.len(), 1);
    let tool = model.frames[0].get_ref();
    assert_eq!(tool.name.get_ref(), "tool");
    assert_eq!(tool.parent.get_ref(), "j_2");
    assert_eq!(values(&tool.xyz), [0.0, 0.0, 0.1]);
    assert_eq!(values(&tool.rpy), [0.0, 0.0, -std::f64::consts::FRAC_PI_4]);
    // l2: m 1.5 at (0, 0, 0.25), diag(0.1, 0.2, 0.3) turned 90° about z: diag(0.2, 0.1, 0.3).
    // Fingers at 0: 0.1 each at (0, 0, 0.15). Total 1.7, com z = (0.375 + 0.03)/1.7.
    // Parallel axis along z only: I_xx, I_yy gain 1.5·(0.25 − c)² + 0.2·(0.15 − c)².
    let (m, com, i) = link_numbers(&model, 1);
    assert!(close(m, 1.7));
    let c = 0.405 / 1.7;
    assert_all_close(&com, &[0.0, 0.0, c]);
    let shift = 1.5 * (0.25 - c) * (0.25 - c) + 0.2 * (0.15 - c) * (0.15 - c);
    // Rotating diag(0.1, 0.2, 0.3) by 90° leaves ~1e-17 off-diagonal round-off.
    assert!((i[0] - (0.2 + shift)).abs() < 1e-15 && (i[1] - (0.1 + shift)).abs() < 1e-15);
    assert!((i[2] - 0.3).abs() < 1e-15);
    assert!(i[3].abs() < 1e-16 && i[4] == 0.0 && i[5] == 0.0);
}

#[test]
fn locked_prismatic_joints_move_their_links_along_the_axis() {
    // Fingers open by 0.02 each along ±y of the tool flange (yawed −45° in l2's frame): they
    // move symmetrically, so the composite com is unchanged but I_zz and the xy-plane terms
    // grow by 2·0.1·0.02² (each finger 0.02 from the z axis).
    let closed = import_arm(&finger_locks(0.0), &ImportOptions::default()).expect("import");
    let open = import_arm(&finger_locks(0.02), &ImportOptions::default()).expect("import");
    let (m0, c0, i0) = link_numbers(&closed, 1);
    let (m1, c1, i1) = link_numbers(&open, 1);
    assert_eq!(m0, m1);
    assert_all_close(&c1, &c0);
    let d = 2.0 * 0.1 * 0.02 * 0.02;
    // In l2's frame the fingers sit at ±0.02·(sin 45°, cos 45°, 0) from their closed position;
    // each adds m(|r|²E − r rᵀ) about the (unchanged) centre of mass:
    //   I_xx += d/2, I_yy += d/2, I_zz += d, I_xy −= d/2.
    assert!((i1[0] - i0[0] - d / 2.0).abs() < 1e-15);
    assert!((i1[1] - i0[1] - d / 2.0).abs() < 1e-15);
    assert!((i1[2] - i0[2] - d).abs() < 1e-15);
    assert!((i1[3] - i0[3] + d / 2.0).abs() < 1e-15);
}

#[test]
fn locked_revolute_joint_rotates_its_subtree() {
    // With j1 locked at 90°, j-2 is the only joint; its origin composes j1's origin, the 90°
    // turn about z and the flange.
    let mut locks = finger_locks(0.0);
    locks.push(("j1".to_string(), std::f64::consts::FRAC_PI_2));
    let model = import_arm(&locks, &ImportOptions::default()).expect("import");
    assert_eq!(model.joints.len(), 1);
    let o = model.joints[0]
        .get_ref()
        .origin
        .as_ref()
        .expect("origin")
        .get_ref();
    // j1 turns 90° about z, the flange adds another 90°: (0.3, 0, 0) in the flange frame points
    // along −x of the base, so the origin is (−0.3, 0, 0.833) with R = Rz(180°)·Rx(−90°).
    let xyz = values(&o.xyz);
    assert!((xyz[0] + 0.3).abs() < 1e-15 && xyz[1].abs() < 1e-15 && (xyz[2] - 0.833).abs() < 1e-15);
    let r = rigid::rotation_from_rpy(&[values(&o.rpy)[0], values(&o.rpy)[1], values(&o.rpy)[2]]);
    let expected = rigid::mat_mul(
        &rigid::rotation_from_rpy(&[0.0, 0.0, std::f64::consts::PI]),
        &rigid::rotation_from_rpy(&[-std::f64::consts::FRAC_PI_2, 0.0, 0.0]),
    );
    for a in 0..3 {
        for b in 0..3 {
            assert!((r[a][b] - expected[a][b]).abs() < 1e-15);
        }
    }
}

#[test]
fn base_mounted_mechanisms_and_base_mass_are_ignored() {
    // The turntable (continuous, on the base) needs no lock, and neither it nor the base's
    // 7 kg appear anywhere.
    let model = import_arm(&finger_locks(0.0), &ImportOptions::default()).expect("import");
    let total: f64 = (0..model.joints.len())
        .map(|k| link_numbers(&model, k).0)
        .sum();
    assert!(close(total, 3.5 + 1.7));
}

#[test]
fn model_section_and_default_name() {
    let model = import_arm(&finger_locks(0.0), &ImportOptions::default()).expect("import");
    assert_eq!(
        model.model.name.as_ref().expect("name").get_ref(),
        "test_arm"
    );
    assert_eq!(values(&model.model.gravity), [0.0, 0.0, -9.81]);
    assert!(
        model
            .model
            .source
            .as_deref()
            .unwrap_or("")
            .contains("arm.urdf")
    );
    let named = import_arm(
        &finger_locks(0.0),
        &ImportOptions {
            name: Some("mine".to_string()),
            ..ImportOptions::default()
        },
    )
    .expect("import");
    assert_eq!(named.model.name.as_ref().expect("name").get_ref(), "mine");
}

#[test]
fn symbolic_inertia_makes_named_parameters_with_nominal_values() {
    let options = ImportOptions {
        symbolic_inertia: true,
        ..ImportOptions::default()
    };
    let model = import_arm(&finger_locks(0.0), &options).expect("import");
    let numeric = import_arm(&finger_locks(0.0), &ImportOptions::default()).expect("import");
    assert_eq!(model.parameters.len(), 20);
    let suffixes = [
        "m", "cx", "cy", "cz", "ixx", "iyy", "izz", "ixy", "ixz", "iyz",
    ];
    for (k, coordinate) in ["j1", "j_2"].iter().enumerate() {
        let (m, com, i) = link_numbers(&numeric, k);
        let nominal: Vec<f64> = [m].into_iter().chain(com).chain(i).collect();
        for (suffix, expected) in suffixes.iter().zip(nominal) {
            let name = format!("{coordinate}_{suffix}");
            match model.parameters.get(&name).map(|p| p.get_ref()) {
                Some(ParamSpec::Symbol(s)) => {
                    assert_eq!(s.nominal, Some(expected), "{name}");
                    assert!(s.doc.as_deref().unwrap_or("").contains("link frame"));
                }
                other => panic!("{name}: {other:?}"),
            }
        }
        let link = model.joints[k].get_ref().link.get_ref();
        let mass = link.mass.as_ref().expect("mass").get_ref();
        assert_eq!(mass, &Scalar::Expr(format!("{coordinate}_m")));
        let iyz = link
            .inertia
            .as_ref()
            .expect("inertia")
            .get_ref()
            .iyz
            .as_ref()
            .expect("iyz");
        assert_eq!(iyz.get_ref(), &Scalar::Expr(format!("{coordinate}_iyz")));
    }
}

#[test]
fn toml_text_round_trips_exactly() {
    for symbolic in [false, true] {
        let options = ImportOptions {
            symbolic_inertia: symbolic,
            ..ImportOptions::default()
        };
        let model = import_arm(&finger_locks(0.0), &options).expect("import");
        let text = to_toml(
            &model,
            "arm.urdf",
            "robodyn import arm.urdf --base base_link",
        )
        .expect("toml");
        assert!(text.starts_with("# Generated by `robodyn import` from the URDF arm.urdf"));
        assert!(text.contains("# Command: robodyn import arm.urdf --base base_link\n"));
        let back: ModelFile = toml::from_str(&text).expect("parse");
        for k in 0..model.joints.len() {
            if !symbolic {
                assert_eq!(link_numbers(&back, k), link_numbers(&model, k));
            }
            let o = |m: &ModelFile| {
                let o = m.joints[k]
                    .get_ref()
                    .origin
                    .as_ref()
                    .expect("origin")
                    .get_ref()
                    .clone();
                (values(&o.xyz), values(&o.rpy))
            };
            assert_eq!(o(&back), o(&model));
        }
        // Compared as sets: the toml crate's deserializer sorts table keys.
        let sorted = |m: &ModelFile| {
            let mut v: Vec<_> = m
                .parameters
                .iter()
                .map(|(k, p)| (k.clone(), p.get_ref().clone()))
                .collect();
            v.sort_by(|a, b| a.0.cmp(&b.0));
            v
        };
        assert_eq!(sorted(&back), sorted(&model));
        if !symbolic {
            let again = to_toml(
                &back,
                "arm.urdf",
                "robodyn import arm.urdf --base base_link",
            )
            .expect("toml");
            assert_eq!(text, again);
        }
    }
}

// ---- error messages ----

#[test]
fn malformed_xml_is_reported_with_the_file() {
    let e = err(import(
        src("<robot name='x'><link name='a'>"),
        "a",
        "b",
        &[],
        &ImportOptions::default(),
    ));
    assert!(e.starts_with("malformed URDF arm.urdf: "), "{e}");
}

#[test]
fn unreadable_file_is_reported() {
    let path = Path::new("/nonexistent/robot.urdf");
    let e = err(import(
        UrdfSource::Path(path),
        "a",
        "b",
        &[],
        &ImportOptions::default(),
    ));
    assert!(
        e.starts_with("cannot read URDF file /nonexistent/robot.urdf: "),
        "{e}"
    );
}

#[test]
fn missing_base_and_tip_links_are_named() {
    let e = err(import(
        src(ARM),
        "nope",
        "l2",
        &[],
        &ImportOptions::default(),
    ));
    assert_eq!(e, "arm.urdf: link 'nope' (the base) is not defined");
    let e = err(import(
        src(ARM),
        "base_link",
        "gone",
        &[],
        &ImportOptions::default(),
    ));
    assert_eq!(e, "arm.urdf: link 'gone' (the tip) is not defined");
}

#[test]
fn joint_naming_an_undefined_link_is_reported() {
    let urdf = r#"<robot name="r"><link name="a"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
      <limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let e = err(import(src(urdf), "a", "b", &[], &ImportOptions::default()));
    assert_eq!(
        e,
        "arm.urdf: link 'b' (the child of joint 'j') is not defined"
    );
}

#[test]
fn disconnected_base_and_tip_say_which_way() {
    let e = err(import(src(ARM), "l2", "l1", &[], &ImportOptions::default()));
    assert_eq!(
        e,
        "arm.urdf: base link 'l2' and tip link 'l1' are not connected: the base is below the \
         tip (swap --base and --tip)"
    );
    let e = err(import(
        src(ARM),
        "sensor",
        "l2",
        &[],
        &ImportOptions::default(),
    ));
    assert_eq!(
        e,
        "arm.urdf: base link 'sensor' and tip link 'l2' are not connected: the tip is not below \
         the base; the path from the root 'world' to the tip is world -> base_link -> l1 -> \
         flange1 -> l2"
    );
    let urdf = r#"<robot name="r"><link name="a"/><link name="b"/></robot>"#;
    let e = err(import(src(urdf), "a", "b", &[], &ImportOptions::default()));
    assert_eq!(
        e,
        "arm.urdf: base link 'a' and tip link 'b' are not connected: they belong to separate \
         trees rooted at 'b' and 'a'"
    );
}

#[test]
fn unlocked_gripper_joint_asks_for_a_lock() {
    let e = err(import_arm(&[], &ImportOptions::default()));
    assert_eq!(
        e,
        "arm.urdf: joint 'finger_joint_l' (prismatic) is off the chain but moves with it (its \
         parent link 'tool_flange' is carried by joint 'j-2'); pass --lock finger_joint_l=VALUE \
         to hold it at a fixed value"
    );
    // A movable joint beyond the tip also moves with the chain.
    let e = err(import(
        src(ARM),
        "base_link",
        "l2",
        &[],
        &ImportOptions::default(),
    ));
    assert!(
        e.contains("joint 'finger_joint_l' (prismatic)")
            && e.contains("--lock finger_joint_l=VALUE"),
        "{e}"
    );
}

#[test]
fn unsupported_joint_types_are_named() {
    let floating = ARM.replace(
        r#"name="j1" type="revolute""#,
        r#"name="j1" type="floating""#,
    );
    let e = err(import_arm_text(&floating));
    assert_eq!(
        e,
        "arm.urdf: joint 'j1' has type floating, which cannot be imported (supported: revolute, \
         continuous, prismatic, fixed) (on the chain from 'base_link' to 'tool_flange')"
    );
    let planar = ARM.replace(
        r#"name="sensor_mount" type="fixed""#,
        r#"name="sensor_mount" type="planar""#,
    );
    let e = err(import_arm_text(&planar));
    assert_eq!(
        e,
        "arm.urdf: joint 'sensor_mount' has type planar, which cannot be imported (supported: \
         revolute, continuous, prismatic, fixed) (its parent link 'l1' is carried by joint 'j1')"
    );
}

fn import_arm_text(text: &str) -> Result<ModelFile, UrdfImportError> {
    import(
        src(text),
        "base_link",
        "tool_flange",
        &finger_locks(0.0),
        &ImportOptions::default(),
    )
}

#[test]
fn bad_locks_are_reported() {
    let lock = |j: &str, v: f64| vec![(j.to_string(), v)];
    let e = err(import_arm(&lock("elbow", 0.0), &ImportOptions::default()));
    assert_eq!(
        e,
        "arm.urdf: --lock names joint 'elbow', which is not defined"
    );
    let e = err(import_arm(
        &lock("tool_joint", 0.0),
        &ImportOptions::default(),
    ));
    assert_eq!(
        e,
        "arm.urdf: --lock names joint 'tool_joint', which is fixed; only movable joints can be locked"
    );
    let mut twice = finger_locks(0.0);
    twice.push(("finger_joint_l".to_string(), 0.01));
    let e = err(import_arm(&twice, &ImportOptions::default()));
    assert_eq!(
        e,
        "arm.urdf: joint 'finger_joint_l' is locked more than once"
    );
    let e = err(import_arm(
        &lock("finger_joint_l", f64::NAN),
        &ImportOptions::default(),
    ));
    assert_eq!(
        e,
        "arm.urdf: the lock value of joint 'finger_joint_l' is NaN, not a finite number"
    );
}

#[test]
fn chain_without_movable_joint_is_reported() {
    let e = err(import(
        src(ARM),
        "l1",
        "sensor",
        &[],
        &ImportOptions::default(),
    ));
    assert_eq!(
        e,
        "arm.urdf: there is no movable joint between base link 'l1' and tip link 'sensor'"
    );
}

#[test]
fn zero_axis_and_bad_numbers_are_reported() {
    let zero = ARM.replace(r#"<axis xyz="0 0 2"/>"#, r#"<axis xyz="0 0 0"/>"#);
    let e = err(import_arm_text(&zero));
    assert_eq!(
        e,
        "arm.urdf: joint 'j-2' has axis [0.0, 0.0, 0.0], which has zero length"
    );
    let negative = ARM.replace(r#"<mass value="1.5"/>"#, r#"<mass value="-1.5"/>"#);
    let e = err(import_arm_text(&negative));
    assert_eq!(e, "arm.urdf: the mass of link 'l2' is -1.5, negative");
    let nan = ARM.replace(r#"<origin xyz="0.3 0 0""#, r#"<origin xyz="0.3 nan 0""#);
    let e = err(import_arm_text(&nan));
    assert_eq!(
        e,
        "arm.urdf: the origin of joint 'j-2' is NaN, not a finite number"
    );
}

#[test]
fn structural_errors_are_reported() {
    let two_parents = ARM.replace(r#"<child link="sensor"/>"#, r#"<child link="l2"/>"#);
    let e = err(import_arm_text(&two_parents));
    assert_eq!(
        e,
        "malformed URDF arm.urdf: link 'l2' is the child of two joints, 'sensor_mount' and 'j-2'"
    );
    let dup = ARM.replace(
        r#"<link name="tool_flange"/>"#,
        r#"<link name="tool_flange"/><link name="l1"/>"#,
    );
    let e = err(import_arm_text(&dup));
    assert_eq!(e, "malformed URDF arm.urdf: link 'l1' is defined twice");
}

/// The whole tree below the root: every moving joint, depth first with each link's child joints
/// by name, parents written where they are not the previous joint, each moving leaf link a
/// frame placed in its body; the turntable (on the base) is a coordinate of its own now.
#[test]
fn the_whole_tree_is_imported_without_a_tip() {
    let m = import_tree(src(ARM), None, &[], &ImportOptions::default()).expect("imports");
    let names: Vec<&str> = m
        .joints
        .iter()
        .map(|j| j.get_ref().name.get_ref().as_str())
        .collect();
    assert_eq!(
        names,
        [
            "j1",
            "j_2",
            "finger_joint_l",
            "finger_joint_r",
            "turntable_joint"
        ]
    );
    let parents: Vec<Option<&str>> = m
        .joints
        .iter()
        .map(|j| j.get_ref().parent.as_ref().map(|p| p.get_ref().as_str()))
        .collect();
    assert_eq!(parents, [None, None, None, Some("j_2"), Some("base")]);
    let frames: Vec<(&str, &str)> = m
        .frames
        .iter()
        .map(|f| {
            (
                f.get_ref().name.get_ref().as_str(),
                f.get_ref().parent.get_ref().as_str(),
            )
        })
        .collect();
    // sensor is a leaf too, fixed to l1 (body of j1)
    assert_eq!(
        frames,
        [
            ("sensor", "j1"),
            ("finger_l", "finger_joint_l"),
            ("finger_r", "finger_joint_r"),
            ("turntable", "turntable_joint")
        ]
    );
    // the right finger's origin: tool_joint then its own origin, in l2's frame (composed)
    let f = m.joints[3].get_ref();
    let o = f.origin.as_ref().expect("origin").get_ref();
    let xyz: Vec<f64> = o
        .xyz
        .as_ref()
        .expect("xyz")
        .get_ref()
        .iter()
        .map(value)
        .collect();
    assert!(
        (xyz[2] - 0.15).abs() < 1e-15 && xyz[0].abs() < 1e-15,
        "{xyz:?}"
    );
    // the model resolves, and its joints form the tree above
    let text = toml::to_string(&m).expect("toml");
    let robot = crate::model::parse_str(&text, "arm.urdf", "arm").expect("resolves");
    assert_eq!(robot.parents(), [None, Some(0), Some(1), Some(1), None]);
}

/// A whole-tree import with two root links and no `--base` names the roots; a floating joint
/// in the tree is refused with its name; a base with nothing movable below it is named.
#[test]
fn tree_import_errors() {
    let two_roots = ARM.replace(
        r#"<joint name="world_joint" type="fixed"><parent link="world"/><child link="base_link"/></joint>"#,
        "",
    );
    assert_eq!(
        err(import_tree(
            src(&two_roots),
            None,
            &[],
            &ImportOptions::default()
        )),
        "arm.urdf: the URDF has 2 root links (world, base_link); pass --base LINK"
    );
    let floating = ARM.replace(
        r#"name="turntable_joint" type="continuous""#,
        r#"name="turntable_joint" type="floating""#,
    );
    assert_eq!(
        err(import_tree(
            src(&floating),
            None,
            &[],
            &ImportOptions::default()
        )),
        "arm.urdf: joint 'turntable_joint' has type floating, which cannot be imported (supported: revolute, continuous, prismatic, fixed) (in the tree below 'world')"
    );
    assert_eq!(
        err(import_tree(
            src(ARM),
            Some("sensor"),
            &[],
            &ImportOptions::default()
        )),
        "arm.urdf: there is no movable joint below base link 'sensor'"
    );
}

/// A moving joint with a `<mimic>` is an error naming it and its leader, unless it is locked or
/// imported as an independent coordinate on request.
#[test]
fn mimic_joints_are_named_or_independent_on_request() {
    let mimic = ARM.replace(
        r#"<axis xyz="0 -1 0"/>"#,
        r#"<axis xyz="0 -1 0"/><mimic joint="finger_joint_l" multiplier="1"/>"#,
    );
    assert!(mimic.contains("<mimic"));
    assert_eq!(
        err(import_tree(
            src(&mimic),
            None,
            &[],
            &ImportOptions::default()
        )),
        "arm.urdf: 'finger_joint_r' mimics 'finger_joint_l' (a <mimic> couples a joint to another, which robodyn does not model); lock the mimicking joint with --lock JOINT=VALUE, or pass --independent-mimic to import it as an independent coordinate (as Pinocchio does by default)"
    );
    let independent = ImportOptions {
        independent_mimic: true,
        ..ImportOptions::default()
    };
    let m = import_tree(src(&mimic), None, &[], &independent).expect("imports");
    assert_eq!(m.joints.len(), 5);
    let locked = [("finger_joint_r".to_string(), 0.0)];
    let m = import_tree(src(&mimic), None, &locked, &ImportOptions::default()).expect("imports");
    assert_eq!(m.joints.len(), 4);
}
