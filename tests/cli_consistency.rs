//! The command line's shared conventions: `-q/--quiet` on every subcommand, `--json` where
//! results are printed, examples in `fair --help`, shell completions and man pages.

use std::path::Path;
use std::process::Output;

#[path = "support/cli.rs"]
mod cli;
use cli::{fair, ok, s, scene};

fn json(out: &Output) -> serde_json::Value {
    ok(out);
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

/// An open mesh: `fair energy` notes the vertices left out near its boundary.
fn sphere_cap(dir: &Path) -> std::path::PathBuf {
    scene(dir, "cap.obj", "sphere-cap", &["--level", "3"])
}

#[test]
fn quiet_silences_the_notes_of_energy_and_render() {
    let dir = tempfile::tempdir().unwrap();
    let cap = sphere_cap(dir.path());
    let png = dir.path().join("cap.png");
    for (loud, quiet) in [
        (vec!["energy", s(&cap)], vec!["energy", s(&cap), "--quiet"]),
        (
            vec!["render", s(&cap), "-o", s(&png), "--size", "64x48"],
            vec!["render", s(&cap), "-o", s(&png), "--size", "64x48", "-q"],
        ),
    ] {
        let loud = fair(&loud);
        ok(&loud);
        assert!(!loud.stderr.is_empty(), "expected a note without --quiet");
        let quiet_out = fair(&quiet);
        ok(&quiet_out);
        assert!(
            quiet_out.stderr.is_empty(),
            "{quiet:?}: {}",
            String::from_utf8_lossy(&quiet_out.stderr)
        );
    }
}

#[test]
fn every_subcommand_accepts_quiet() {
    let dir = tempfile::tempdir().unwrap();
    let cap = sphere_cap(dir.path());
    let (obj, png) = (dir.path().join("c.obj"), dir.path().join("c.png"));
    let (out_dir, ico) = (dir.path().join("man"), dir.path().join("ico.obj"));
    std::fs::create_dir(&out_dir).unwrap();
    let runs: Vec<Vec<&str>> = vec![
        vec!["info", s(&cap), "-q"],
        vec!["energy", s(&cap), "-q"],
        vec!["convert", s(&cap), "-o", s(&obj), "-q"],
        vec!["scene", "icosphere", "--level", "1", "-o", s(&ico), "-q"],
        vec!["render", s(&cap), "-o", s(&png), "--size", "32x32", "-q"],
        vec!["completions", "bash", "-q"],
        vec!["man", "--out-dir", s(&out_dir), "-q"],
        vec![s(&ico), "-o", s(&obj), "-q", "--overwrite"],
    ];
    for args in runs {
        let out = fair(&args);
        ok(&out);
        assert!(
            out.stderr.is_empty(),
            "{args:?} wrote to stderr: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn scene_convert_and_render_print_json() {
    let dir = tempfile::tempdir().unwrap();
    let (ico, ply, png) = (
        dir.path().join("ico.obj"),
        dir.path().join("ico.ply"),
        dir.path().join("ico.png"),
    );
    let v = json(&fair(&[
        "scene",
        "icosphere",
        "--level",
        "2",
        "-o",
        s(&ico),
        "--json",
    ]));
    assert_eq!(v["vertices"], 162);
    assert_eq!(v["faces"], 320);
    assert_eq!(v["scene"], "icosphere");
    let v = json(&fair(&["convert", s(&ico), "-o", s(&ply), "--json"]));
    assert_eq!(v["vertices"], 162);
    assert_eq!(v["reoriented_faces"], 0);
    let v = json(&fair(&[
        "render",
        s(&ply),
        "-o",
        s(&png),
        "--size",
        "40x30",
        "--json",
    ]));
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(40), Some(30))
    );
    let coverage = v["coverage"].as_f64().unwrap();
    assert!(coverage > 0.3 && coverage < 0.9, "coverage {coverage}");
}

#[test]
fn help_shows_examples() {
    let out = fair(&["--help"]);
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Examples:"), "{text}");
    for cmd in [
        "fair render",
        "fair info",
        "fair completions",
        "--fill-holes",
    ] {
        assert!(text.contains(cmd), "no example of {cmd}");
    }
}

#[test]
fn completions_cover_every_subcommand() {
    for (shell, marker) in [
        ("bash", "_fair()"),
        ("zsh", "#compdef fair"),
        ("fish", "complete -c fair"),
    ] {
        let out = fair(&["completions", shell]);
        ok(&out);
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains(marker), "{shell}: no {marker}");
        for sub in ["info", "energy", "render", "man", "completions"] {
            assert!(text.contains(sub), "{shell}: {sub} missing");
        }
    }
    let out = fair(&["completions", "tcsh"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "an unknown shell is a usage error"
    );
}

#[test]
fn man_pages_are_generated() {
    let out = fair(&["man"]);
    ok(&out);
    let page = String::from_utf8_lossy(&out.stdout);
    assert!(
        page.starts_with(".ie") || page.contains(".TH fair"),
        "{page}"
    );
    assert!(
        page.contains("fill\\-holes"),
        "the page lists the fairing options"
    );
    let dir = tempfile::tempdir().unwrap();
    ok(&fair(&["man", "--out-dir", s(dir.path())]));
    for name in ["fair.1", "fair-render.1", "fair-info.1", "fair-energy.1"] {
        let text = std::fs::read_to_string(dir.path().join(name)).expect(name);
        assert!(text.contains(".TH"), "{name} is no man page");
    }
    let missing = dir.path().join("nope");
    let out = fair(&["man", "--out-dir", s(&missing)]);
    assert_eq!(out.status.code(), Some(2));
}
