//! `fem reduce` and `fem inspect`.

use crate::{fem, fem_ok, scratch};

#[test]
fn reduce_then_inspect_the_cabinet() {
    let dir = scratch("reduce_cabinet");
    let body = dir.join("cabinet.dvb");
    let json = dir.join("inspect.json");
    let vtu = dir.join("shapes.vtu");
    let stdout = fem_ok(&[
        "reduce",
        "meshes/cabinet_2k.msh",
        "--thickness",
        "1mm",
        "--fix",
        "feet",
        "--interface",
        "spring_top_left",
        "--interface",
        "spring_top_right",
        "--interface-point",
        "hook=0,0.85,0@40mm",
        "--interface-mass",
        "1e-6,1e-6",
        "--modes",
        "8",
        "--out",
        body.to_str().unwrap(),
        "--vtu",
        vtu.to_str().unwrap(),
    ]);
    assert!(
        stdout.contains("spider to") && stdout.contains("stress modes: yes"),
        "{stdout}"
    );
    let out = fem(&[
        "inspect",
        body.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // 3 interface points x 6 DOFs + 8 fixed-interface modes.
    assert_eq!(v["modes"].as_array().unwrap().len(), 3 * 6 + 8);
    assert_eq!(v["interface"].as_array().unwrap().len(), 3);
    assert!(v["mass_properties"]["mass"].as_f64().unwrap() > 10.0);
    let f: Vec<f64> = v["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["frequency_hz"].as_f64().unwrap())
        .collect();
    assert!(
        f.windows(2).all(|w| w[0] <= w[1] + 1e-9) && f[0] > 1.0,
        "{f:?}"
    );
    assert!(std::fs::read_to_string(&vtu).unwrap().contains("mode_1 ("));

    // A truncated file is refused with a clear message.
    let bytes = std::fs::read(&body).unwrap();
    let cut = dir.join("cut.dvb");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let out = fem(&["inspect", cut.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("truncated"));
}

#[test]
fn bad_interfaces_are_refused() {
    let dir = scratch("reduce_bad");
    let body = dir.join("x.dvb");
    for (args, needle) in [
        (vec!["--interface", "feet"], "exactly one node"),
        (vec!["--interface-point", "far=5,5,5@1mm"], "no shell node"),
        (vec!["--interface", "lid"], "lid"),
        (vec![], "no interface point"),
    ] {
        let mut a = vec![
            "reduce",
            "meshes/cabinet_2k.msh",
            "--fix",
            "feet",
            "--out",
            body.to_str().unwrap(),
        ];
        a.extend(args.iter());
        let out = fem(&a);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{a:?}");
        assert!(stderr.contains(needle), "{a:?}: {stderr}");
        assert!(!body.exists(), "a failed run left {}", body.display());
    }
}
