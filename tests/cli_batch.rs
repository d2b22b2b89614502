//! `fair batch` through the binary: outputs equal single runs, a corrupt file fails alone,
//! shards partition the inputs, `--resume` redoes nothing, bad usage exits 2.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fair(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_fair"));
    command.args(args);
    for var in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_COUNT",
    ] {
        command.env_remove(var);
    }
    command.envs(env.iter().copied());
    command.output().expect("run fair")
}

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

/// A folder with four scenes and one corrupt file (a face refers to a missing vertex).
fn inputs(dir: &Path, corrupt: bool) -> PathBuf {
    let folder = dir.join("in");
    std::fs::create_dir_all(&folder).unwrap();
    for name in [
        "noisy-sphere-4.obj",
        "noisy-torus-64x32.obj",
        "sphere-cap-4.obj",
        "torus-hole-64x32.obj",
    ] {
        std::fs::copy(scene(name), folder.join(name)).unwrap();
    }
    if corrupt {
        std::fs::write(folder.join("corrupt.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 9\n").unwrap();
    }
    folder
}

/// The report lines by input file name.
fn lines(stdout: &[u8]) -> BTreeMap<String, serde_json::Value> {
    String::from_utf8_lossy(stdout)
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).expect("one JSON object a line"))
        .map(|v| {
            let name = Path::new(v["input"].as_str().unwrap())
                .file_name()
                .unwrap()
                .to_string_lossy()
                .into_owned();
            (name, v)
        })
        .collect()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_corrupt_file_fails_alone_and_the_others_equal_single_runs() {
    let dir = tempfile::tempdir().unwrap();
    let folder = inputs(dir.path(), true);
    let out = dir.path().join("out");
    let run = fair(
        &["batch", s(&folder), "-o", s(&out), "--jobs", "2", "-q"],
        &[],
    );
    assert_eq!(run.status.code(), Some(1));
    let report = lines(&run.stdout);
    assert_eq!(report.len(), 5);
    assert_eq!(report["corrupt.obj"]["status"], "failed");
    assert_eq!(report["corrupt.obj"]["error"]["exit_code"], 2);
    assert!(!out.join("corrupt.obj").exists());
    for name in [
        "noisy-sphere-4.obj",
        "noisy-torus-64x32.obj",
        "sphere-cap-4.obj",
    ] {
        assert_eq!(report[name]["status"], "ok");
        let single = dir.path().join(format!("single-{name}"));
        let one = fair(&[s(&folder.join(name)), "-o", s(&single), "-q"], &[]);
        assert!(one.status.success());
        assert_eq!(
            std::fs::read(out.join(name)).unwrap(),
            std::fs::read(&single).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn shards_partition_the_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let folder = inputs(dir.path(), true);
    let mut seen = Vec::new();
    for i in 0..2 {
        let shard = format!("{i}/2");
        let run = fair(
            &[
                "batch",
                s(&folder),
                "-o",
                s(&dir.path().join("out")),
                "--shard",
                &shard,
                "-q",
            ],
            &[],
        );
        let got = lines(&run.stdout);
        assert!(got
            .values()
            .all(|l| l["shard"] == serde_json::json!([i, 2])));
        seen.extend(got.into_keys());
    }
    seen.sort();
    let mut all: Vec<String> = std::fs::read_dir(&folder)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    all.sort();
    assert_eq!(seen, all);
    // Slurm: task 0 of 5 gets the first input only (sorted by path).
    let run = fair(
        &[
            "batch",
            s(&folder),
            "-o",
            s(&dir.path().join("slurm")),
            "-q",
        ],
        &[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "5"),
        ],
    );
    assert_eq!(
        lines(&run.stdout).into_keys().collect::<Vec<_>>(),
        [all[0].clone()]
    );
}

#[test]
fn resume_skips_what_is_done() {
    let dir = tempfile::tempdir().unwrap();
    let folder = inputs(dir.path(), false);
    let out = dir.path().join("out");
    let args = [
        "batch",
        s(&folder),
        "-o",
        s(&out),
        "-q",
        "--",
        "--fill-holes",
    ];
    assert!(fair(&args, &[]).status.success());
    let stamp = |name: &str| {
        std::fs::metadata(out.join(name))
            .unwrap()
            .modified()
            .unwrap()
    };
    let before = stamp("torus-hole-64x32.obj");
    let mut resumed = args.to_vec();
    resumed.insert(4, "--resume");
    let run = fair(&resumed, &[]);
    assert!(run.status.success());
    let report = lines(&run.stdout);
    assert_eq!(report.len(), 4);
    assert!(report.values().all(|l| l["status"] == "skipped"));
    assert_eq!(stamp("torus-hole-64x32.obj"), before);
}

#[test]
fn bad_usage_exits_2_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let folder = inputs(dir.path(), false);
    let out = dir.path().join("out");
    for extra in [
        vec!["--shard", "2/2"],
        vec!["--jobs", "0"],
        vec!["--", "--log", "x.csv"],
        vec!["--", "--tau", "-1"],
    ] {
        let mut args = vec!["batch", s(&folder), "-o", s(&out)];
        args.extend(extra.iter().copied());
        let run = fair(&args, &[]);
        assert_eq!(run.status.code(), Some(2), "{extra:?}");
        assert!(run.stdout.is_empty());
    }
    let missing = fair(&["batch", "no/such/*.obj", "-o", s(&out)], &[]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(!out.exists());
}

#[test]
fn a_manifest_output_stays_in_the_output_folder_and_failures_name_their_file() {
    let dir = tempfile::tempdir().unwrap();
    let folder = inputs(dir.path(), false);
    let out = dir.path().join("out");
    for name in ["../escape.obj", "/tmp/escape.obj", "sub/x.obj", ".."] {
        let manifest = dir.path().join("manifest.jsonl");
        let line = serde_json::json!({"input": "in/sphere-cap-4.obj", "output": name});
        std::fs::write(&manifest, format!("{line}\n")).unwrap();
        let run = fair(&["batch", "--manifest", s(&manifest), "-o", s(&out)], &[]);
        assert_eq!(run.status.code(), Some(2), "{name}");
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(
            stderr.contains("must be a file name inside -o DIR"),
            "{stderr}"
        );
        assert!(!dir.path().join("escape.obj").exists());
    }
    // A mesh the pipeline refuses (two faces turned the other way: hole filling needs a
    // consistent orientation) fails with its file's path at the start of the message.
    let text = std::fs::read_to_string(folder.join("sphere-cap-4.obj")).unwrap();
    let mut flipped = false;
    let turned: Vec<String> = text
        .lines()
        .map(|l| match l.strip_prefix("f ") {
            Some(rest) if !flipped => {
                flipped = true;
                let v: Vec<&str> = rest.split_whitespace().collect();
                format!("f {} {} {}", v[0], v[2], v[1])
            }
            _ => l.to_string(),
        })
        .collect();
    let bad = folder.join("turned.obj");
    std::fs::write(&bad, turned.join("\n") + "\n").unwrap();
    let run = fair(
        &["batch", s(&bad), "-o", s(&out), "-q", "--", "--fill-holes"],
        &[],
    );
    assert_eq!(run.status.code(), Some(1));
    let report = lines(&run.stdout);
    let message = report["turned.obj"]["error"]["message"].as_str().unwrap();
    assert!(message.starts_with(s(&bad)), "{message}");
    assert!(message.contains("oriented"), "{message}");
}
