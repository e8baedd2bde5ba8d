//! Rule: the URDF loader turns a valid tree into the exact reduced model (fixed joints lumped by
//! the parallel-axis theorem) and rejects every malformed machine with an error that names the
//! file and the link or joint, without a panic or an abort.

mod common;

use std::path::Path;

use boomlab::model::urdf::{load_file, load_str};

fn hiab_text() -> String {
    std::fs::read_to_string(common::repo().join("urdf/hiab031.urdf")).unwrap()
}

fn err_of(text: &str) -> String {
    match load_str(text, Path::new("bad.urdf")) {
        Ok(_) => panic!("accepted a bad URDF"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn hiab031_has_the_papers_geometry_and_lumped_payload() {
    let m = load_file(&common::repo().join("urdf/hiab031.urdf")).unwrap();
    assert_eq!(m.joints.len(), 2);
    assert_eq!(
        (m.joints[0].name.as_str(), m.joints[1].name.as_str()),
        ("lift", "tilt")
    );
    // l1 = 1.6 m (paper Fig. 3): the tilt joint sits 1.6 m along link 1's +y.
    let t = m.joints[1].x_pj.translation.vector;
    assert!((t - nalgebra::Vector3::new(0.0, 1.6, 0.0)).norm() < 1e-12);
    // l2 = 1.65 m: the payload frame sits 1.65 m along link 2's +y.
    let p = m.frame("payload").unwrap();
    assert_eq!(p.body, 2);
    assert!((p.x_bf.translation.vector - nalgebra::Vector3::new(0.0, 1.65, 0.0)).norm() < 1e-12);
    // Body 2 = link 2 (140 kg, COM 0.75 m) + payload (475 kg at 1.65 m), lumped exactly.
    let b2 = &m.bodies[2];
    assert!((b2.mass_kg - 615.0).abs() < 1e-9);
    let c = (140.0 * 0.75 + 475.0 * 1.65) / 615.0;
    assert!((b2.p_bc_b.y - c).abs() < 1e-12);
    let ixx = 32.23 + 140.0 * (0.75 - c).powi(2) + 12.17 + 475.0 * (1.65 - c).powi(2);
    assert!(
        (b2.inertia_c_b[(0, 0)] - ixx).abs() < 1e-9,
        "{} vs {ixx}",
        b2.inertia_c_b[(0, 0)]
    );
    // Axes along x; angle 0 = link 1 horizontal along +y (world Z up).
    let x_wb = m.body_poses(&[0.0, 0.0]);
    let tip = m.frame_pose(p, &x_wb).translation.vector;
    assert!((tip - nalgebra::Vector3::new(0.0, 3.25, 1.2)).norm() < 1e-12);
    let x_wb = m.body_poses(&[std::f64::consts::FRAC_PI_2, 0.0]);
    let tip = m.frame_pose(p, &x_wb).translation.vector;
    assert!(
        (tip - nalgebra::Vector3::new(0.0, 0.0, 1.2 + 3.25)).norm() < 1e-12,
        "positive lift raises the boom"
    );
}

#[test]
fn joint_limits_are_where_the_545_mm_strokes_end_and_contain_the_default_path() {
    let m = load_file(&common::repo().join("urdf/hiab031.urdf")).unwrap();
    let len = |joint: usize, q: f64| {
        let mut qs = vec![1.13, -1.53];
        qs[joint] = q;
        let x = m.body_poses(&qs);
        let name = m.joints[joint].name.clone();
        let a = m
            .frame_pose(m.frame(&format!("{name}_cyl_base")).unwrap(), &x)
            .translation
            .vector;
        let b = m
            .frame_pose(m.frame(&format!("{name}_cyl_rod")).unwrap(), &x)
            .translation
            .vector;
        (b - a).norm()
    };
    for (j, retracted) in [(0, 1.000), (1, 0.800)] {
        let (lo, hi) = m.joints[j].limits.unwrap();
        let (a, b) = (len(j, lo), len(j, hi));
        assert!(
            (a.min(b) - retracted).abs() < 5e-4,
            "joint {j}: retracted {}",
            a.min(b)
        );
        assert!(
            (a.max(b) - a.min(b) - 0.545).abs() < 5e-4,
            "joint {j}: stroke {}",
            a.max(b) - a.min(b)
        );
    }
    // The default path's corners (IK, knuckle configuration) lie inside the limits with margin
    // for the 25 mm cushions.
    for (lift, tilt) in [
        (1.2087, -1.9354),
        (0.7915, -1.2555),
        (0.9334, -0.9854),
        (1.4478, -1.6852),
    ] {
        for (j, q) in [(0, lift), (1, tilt)] {
            let (lo, hi) = m.joints[j].limits.unwrap();
            let l = len(j, q);
            let (la, lb) = (len(j, lo).min(len(j, hi)), len(j, lo).max(len(j, hi)));
            assert!(q > lo && q < hi);
            assert!(
                l > la + 0.025 && l < lb - 0.025,
                "joint {j} at {q}: cylinder {l} in {la}..{lb}"
            );
        }
    }
}

#[test]
fn each_malformed_urdf_gives_an_error_naming_the_element() {
    let base = hiab_text();
    let cases: Vec<(String, &str)> = vec![
        (base.replacen(r#"<mass value="160"/>"#, r#"<mass value="NaN"/>"#, 1), "link `link1`: mass is not finite"),
        (base.replacen(r#"<mass value="160"/>"#, r#"<mass value="-5"/>"#, 1), "link `link1`: mass must be positive"),
        (
            base.replacen(r#"ixx="34.97""#, r#"ixx="-1""#, 1),
            "link `link1`: inertia is not positive definite",
        ),
        (
            base.replacen(r#"<axis xyz="1 0 0"/>"#, r#"<axis xyz="0 0 0"/>"#, 1),
            "joint `lift`: axis",
        ),
        (
            base.replacen(r#"<parent link="link1"/>
    <child link="link2"/>"#, r#"<parent link="nope"/>
    <child link="link2"/>"#, 1),
            "joint `tilt`: parent link `nope` does not exist",
        ),
        (
            base.replacen(r#"<child link="payload"/>"#, r#"<child link="ghost"/>"#, 1),
            "joint `payload_mount`: child link `ghost` does not exist",
        ),
        (
            base.replacen("</robot>", "<link name=\"link1\"/></robot>", 1),
            "link `link1` is defined twice",
        ),
        (
            base.replacen(
                "</robot>",
                r#"<joint name="tilt" type="fixed"><parent link="link2"/><child link="orphan"/></joint><link name="orphan"/></robot>"#,
                1,
            ),
            "joint `tilt` is defined twice",
        ),
        (
            base.replacen(
                "</robot>",
                r#"<joint name="loop" type="fixed"><parent link="payload"/><child link="base_link"/></joint></robot>"#,
                1,
            ),
            "cycle",
        ),
        (
            base.replacen(
                "</robot>",
                r#"<joint name="loop" type="fixed"><parent link="payload"/><child link="link1"/></joint></robot>"#,
                1,
            ),
            "joint `loop`: link `link1` already has parent joint `lift`",
        ),
        (
            base.replacen("</robot>", "<link name=\"orphan\"/></robot>", 1),
            "more than one root link (base_link, orphan)",
        ),
        (
            base.replacen(r#"type="revolute">
    <origin xyz="0 1.6 0""#, r#"type="floating">
    <origin xyz="0 1.6 0""#, 1),
            "joint `tilt`: type Floating is not supported",
        ),
        ("<robot name=\"x\"><link name=\"a\"".to_string(), "bad.urdf"),
        ("this is not xml".to_string(), "not a valid URDF"),
    ];
    for (text, want) in cases {
        let e = err_of(&text);
        assert!(
            e.starts_with("bad.urdf: "),
            "error does not name the file: {e}"
        );
        assert!(e.contains(want), "expected `{want}` in: {e}");
        assert!(!e.contains('\n'), "not one line: {e}");
    }
}

#[test]
fn deeply_nested_xml_is_refused_before_urdf_rs_can_overflow_its_stack() {
    let depth = 20_000;
    let text = format!(
        "<robot name=\"deep\">{}{}</robot>",
        "<a>".repeat(depth),
        "</a>".repeat(depth)
    );
    let e = err_of(&text);
    assert!(e.contains("nesting deeper than 64"), "{e}");
    // Comments and self-closing elements do not count as nesting.
    let ok = hiab_text().replacen(
        "<robot name=\"hiab031\">",
        "<robot name=\"hiab031\"><!-- <a><b><c> --><x/>",
        1,
    );
    assert!(load_str(&ok, Path::new("ok.urdf")).is_ok());
}

/// A small robot: a base, an arm on a revolute joint, and a `tool` link fixed to the arm
/// whose inertial is `tool_inertial`.
fn arm_with_tool(arm_inertia: &str, tool_inertial: &str) -> String {
    format!(
        r#"<robot name="arm">
  <link name="base"/>
  <link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="2"/>{arm_inertia}</inertial></link>
  <link name="tool">{tool_inertial}</link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="tool_fix" type="fixed"><parent link="arm"/><child link="tool"/>
    <origin xyz="1 0 0"/></joint>
</robot>"#
    )
}

/// Rule: what Pinocchio loads is accepted with a warning naming the link or joint: a singular
/// (positive semi-definite) link inertia, such as the near-massless dummy frame links of
/// public robots, lumped into its body; principal moments that violate the triangle
/// inequality; zero mass with an inertia (massless); a revolute joint without limits
/// (unlimited). A moving body whose lumped inertia stays singular is accepted with a warning
/// where its joint still moves an inertia (its body and those beyond it, about its axis), and
/// refused, naming its link and joint, where it moves none; an indefinite inertia is refused.
#[test]
fn singular_link_inertias_are_tolerated_where_the_body_keeps_inertia() {
    let pd = r#"<inertia ixx="0.01" iyy="0.2" izz="0.2" ixy="0" ixz="0" iyz="0"/>"#;
    let zero = r#"<inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>"#;
    let dummy = format!(r#"<inertial><mass value="0.001"/>{zero}</inertial>"#);
    let m = load_str(&arm_with_tool(pd, &dummy), Path::new("arm.urdf")).unwrap();
    assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
    assert!(m.warnings[0].contains("link `tool`") && m.warnings[0].contains("singular"));
    // The dummy's 1 g at 1 m is in the arm's body.
    let arm = m.bodies.iter().find(|b| b.name == "arm").unwrap();
    assert!((arm.mass_kg - 2.001).abs() < 1e-12, "{}", arm.mass_kg);
    // A point-mass arm with a point-mass tool: the body has no inertia about its COM along the
    // arm (both masses on one line), but the shoulder moves 2 kg at 0.5 m and 1 g at 1 m off
    // its axis, 0.501 kg m²: accepted with a warning naming the link and joint.
    let m = load_str(&arm_with_tool(zero, &dummy), Path::new("arm.urdf")).unwrap();
    let w = m.warnings.join("\n");
    assert!(
        w.contains("link `arm`") && w.contains("joint `shoulder`") && w.contains("5.0100e-1 kg m²"),
        "{w}"
    );
    // The same masses on the shoulder's axis: the joint moves no inertia, refused.
    let on_axis = arm_with_tool(zero, &dummy)
        .replace(r#"<origin xyz="0.5 0 0"/>"#, r#"<origin xyz="0 0 0.5"/>"#)
        .replace(
            r#"<origin xyz="1 0 0"/></joint>"#,
            r#"<origin xyz="0 0 1"/></joint>"#,
        );
    let e = load_str(&on_axis, Path::new("arm.urdf"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("link `arm`")
            && e.contains("joint `shoulder`")
            && e.contains("moves no inertia"),
        "{e}"
    );
    // Principal moments no real body has (the triangle inequality), zero mass with an
    // inertia, a revolute joint without <limit>: warnings, as Pinocchio loads them.
    let odd = r#"<inertia ixx="0.5" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/>"#;
    let massless = r#"<inertial><mass value="0"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>"#;
    let text = arm_with_tool(odd, massless).replace(
        r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
        "",
    );
    let m = load_str(&text, Path::new("arm.urdf")).unwrap();
    let w = m.warnings.join("\n");
    assert_eq!(m.warnings.len(), 3, "{w}");
    assert!(
        w.contains("link `arm`: principal inertias") && w.contains("triangle inequality"),
        "{w}"
    );
    assert!(
        w.contains("link `tool`: zero mass")
            && w.contains("joint `shoulder`")
            && w.contains("unlimited"),
        "{w}"
    );
    assert_eq!(m.joints[0].limits, None);
    // Indefinite stays refused.
    let neg = r#"<inertia ixx="-1" iyy="0.2" izz="0.2" ixy="0" ixz="0" iyz="0"/>"#;
    let e = load_str(&arm_with_tool(neg, &dummy), Path::new("arm.urdf"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("link `arm`: inertia is not positive definite"),
        "{e}"
    );
}

/// Rule: what Pinocchio loads but no simulation can use as given is accepted with a warning
/// naming the joint or link: inverted limits (lower above upper) are taken as unlimited, a
/// visual or collision shape of zero size is left out; the machine is otherwise unchanged.
#[test]
fn inverted_limits_and_empty_shapes_are_warnings() {
    let base = hiab_text();
    let inverted = base.replacen(
        r#"lower="0.5198" upper="1.7384""#,
        r#"lower="1.7384" upper="0.5198""#,
        1,
    );
    let m = load_str(&inverted, Path::new("inverted.urdf")).unwrap();
    let w = m.warnings.join("\n");
    assert!(
        w.contains(
            "joint `lift`: lower limit 1.7384 is above upper limit 0.5198; taken as unlimited"
        ),
        "{w}"
    );
    assert_eq!(m.joints[0].limits, None);
    let empty = base.replacen(
        "</robot>",
        r#"<link name="marker"><visual><geometry><sphere radius="0"/></geometry></visual></link>
<joint name="marker_fix" type="fixed"><parent link="link2"/><child link="marker"/></joint></robot>"#,
        1,
    );
    let m = load_str(&empty, Path::new("empty.urdf")).unwrap();
    let w = m.warnings.join("\n");
    assert!(
        w.contains("link `marker` visual 0: sphere radius must be positive; the shape is left out"),
        "{w}"
    );
    let reference = load_str(&base, Path::new("hiab.urdf")).unwrap();
    assert_eq!(m.bodies.len(), reference.bodies.len());
    assert_eq!(
        m.bodies.iter().map(|b| b.visuals.len()).sum::<usize>(),
        reference
            .bodies
            .iter()
            .map(|b| b.visuals.len())
            .sum::<usize>()
    );
}

/// Rule: mesh paths resolve as ROS tools resolve them: `package://NAME/REL` under a search
/// root (ROOT/NAME/REL, ROOT being NAME, or one folder down), `file://` as absolute, anything
/// else relative to the URDF; a mesh not found is a warning naming the link, the shape and
/// where it was looked for, and the robot still loads.
#[test]
fn meshes_resolve_through_the_package_path_and_missing_ones_are_warnings() {
    use boomlab::model::urdf::resolve_mesh;
    let root = std::env::temp_dir().join(format!("boomlab_meshes_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let mesh = root.join("ws/src/arm_description/meshes/link.stl");
    std::fs::create_dir_all(mesh.parent().unwrap()).unwrap();
    std::fs::write(&mesh, b"solid x\nendsolid x\n").unwrap();
    let urdf_dir = root.join("ws/src/arm_description/urdf");
    std::fs::create_dir_all(&urdf_dir).unwrap();
    let pkg = "package://arm_description/meshes/link.stl";
    // One folder down (a workspace's src), the package itself, or its parent.
    for r in ["ws", "ws/src/arm_description", "ws/src"] {
        assert_eq!(
            resolve_mesh(pkg, &urdf_dir, &[root.join(r)]).as_deref(),
            Some(mesh.as_path()),
            "root {r}"
        );
    }
    assert_eq!(resolve_mesh(pkg, &urdf_dir, &[]), None);
    assert_eq!(
        resolve_mesh("../meshes/link.stl", &urdf_dir, &[]).map(|p| p.canonicalize().unwrap()),
        Some(mesh.canonicalize().unwrap())
    );
    let abs = format!("file://{}", mesh.display());
    assert_eq!(
        resolve_mesh(&abs, &urdf_dir, &[]).as_deref(),
        Some(mesh.as_path())
    );
    // A URDF with one mesh found (relative) and one not: a warning for the second only.
    let text = r#"<robot name="arm">
  <link name="base"><visual><geometry><mesh filename="../meshes/link.stl"/></geometry></visual></link>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><box size="1 1 1"/></geometry></visual>
    <visual><geometry><mesh filename="../meshes/gone.stl"/></geometry></visual></link>
  <joint name="j" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
</robot>"#;
    let m = load_str(text, &urdf_dir.join("arm.urdf")).unwrap();
    assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
    assert!(
        m.warnings[0].starts_with("link `arm` visual 1: mesh `../meshes/gone.stl` not found"),
        "{}",
        m.warnings[0]
    );
    let _ = std::fs::remove_dir_all(&root);
}
