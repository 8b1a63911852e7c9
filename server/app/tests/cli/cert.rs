//! `feedtrack cert`: what it refuses writes nothing, and an existing identity is never
//! overwritten.

use crate::common;

fn cert(args: &[&str]) -> (bool, String, String) {
    let out = common::command_in(&[])
        .arg("cert")
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn files(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

#[test]
fn bad_identities_are_refused_by_name_and_existing_ones_are_kept() {
    let dir = common::temp_dir("cert");
    let ids = dir.join("ids");
    let d = ids.to_str().unwrap();
    for (args, says) in [
        (vec!["--dir", d], "nothing to make"),
        (vec!["--dir", d, "--node", "plant"], "expected NAME=ROLES"),
        (
            vec!["--dir", d, "--node", "plant=laser"],
            "\"laser\": expected tracker",
        ),
        (
            vec!["--dir", d, "--node", "ca=tracker"],
            "not ca or console",
        ),
        (
            vec!["--dir", d, "--node", "../x=tracker"],
            "letters, digits",
        ),
    ] {
        let (ok, _, err) = cert(&args);
        assert!(!ok && err.contains(says), "{args:?}: {err}");
        assert!(files(&ids).is_empty(), "{args:?} wrote {:?}", files(&ids));
    }
    let (ok, out, err) = cert(&[
        "--dir",
        d,
        "--console-host",
        "127.0.0.1",
        "--node",
        "drives=winches,actuators",
    ]);
    assert!(ok, "{err}");
    assert_eq!(
        files(&ids),
        [
            "ca.key",
            "ca.pem",
            "console.key",
            "console.pem",
            "drives.key",
            "drives.pem"
        ]
    );
    assert!(out.contains("[network.tls]"), "{out}");
    let before = std::fs::read(ids.join("drives.pem")).unwrap();
    let (ok, out, _) = cert(&["--dir", d, "--node", "drives=tracker"]);
    assert!(ok);
    assert!(
        out.contains("kept  ") && out.contains("drives.pem"),
        "{out}"
    );
    assert_eq!(std::fs::read(ids.join("drives.pem")).unwrap(), before);
    let name = feedtrack_bus::tls::certificate_name(&ids.join("drives.pem")).unwrap();
    assert_eq!(name, "actuators+winches");
}
