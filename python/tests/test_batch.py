"""`fair batch` as a job-array user drives it: a corrupt file fails alone, shards cover
every input exactly once, a resumed run redoes nothing, results equal single runs."""

import json
import os
import shutil

import numpy as np

import meshfair
from conftest import FAIR_SCENES, SCENES, fair_bin, run_cli
import subprocess


def inputs(tmp_path, corrupt=True):
    folder = tmp_path / "in"
    folder.mkdir()
    for name in FAIR_SCENES + ["torus-64x32.obj", "icosphere-4.obj"]:
        shutil.copy(SCENES / name, folder / name)
    if corrupt:
        (folder / "corrupt.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2 9\n")
    return folder


def lines(text):
    return [json.loads(l) for l in text.splitlines() if l.strip()]


def batch(*args, env=None):
    return subprocess.run(
        [str(fair_bin()), "batch", *map(str, args)], capture_output=True, text=True, env=env
    )


def test_a_corrupt_file_fails_alone(tmp_path):
    folder = inputs(tmp_path)
    out = tmp_path / "out"
    result = batch(folder, "-o", out, "--jobs", "2", "-q")
    assert result.returncode == 1
    assert "1 of 6 mesh(es) failed" in result.stderr
    report = {os.path.basename(l["input"]): l for l in lines(result.stdout)}
    assert len(report) == 6
    bad = report.pop("corrupt.obj")
    assert bad["status"] == "failed" and bad["error"]["exit_code"] == 2
    assert "face index 9 out of range" in bad["error"]["message"]
    assert not (out / "corrupt.obj").exists()
    for name, line in report.items():
        assert line["status"] == "ok", line
        assert line["report"]["method"] == "denoise"
        assert (out / name).exists()


def test_shards_cover_every_input_exactly_once(tmp_path):
    folder = inputs(tmp_path, corrupt=False)
    seen = []
    for i in range(3):
        result = batch(folder, "-o", tmp_path / "out", "--shard", f"{i}/3", "-q", "--", "--fill-holes")
        assert result.returncode == 0, result.stderr
        seen += [l["input"] for l in lines(result.stdout)]
    everything = sorted(str(p) for p in folder.iterdir())
    assert sorted(seen) == everything
    # A Slurm array task (--array=1-3) takes its shard from the environment.
    slurm = []
    for task in (1, 2, 3):
        env = dict(os.environ, SLURM_ARRAY_TASK_ID=str(task), SLURM_ARRAY_TASK_MIN="1",
                   SLURM_ARRAY_TASK_COUNT="3")
        result = batch(folder, "-o", tmp_path / "slurm", "-q", env=env)
        assert result.returncode == 0, result.stderr
        got = lines(result.stdout)
        assert {tuple(l["shard"]) for l in got} == {(task - 1, 3)}
        slurm += [l["input"] for l in got]
    assert sorted(slurm) == everything


def test_a_resumed_run_redoes_nothing(tmp_path):
    folder = inputs(tmp_path)
    out, report = tmp_path / "out", tmp_path / "report.jsonl"
    first = batch(folder, "-o", out, "--report", report, "-q")
    assert first.returncode == 1 and first.stdout == ""
    stamps = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    again = batch(folder, "-o", out, "--report", report, "--resume", "-q")
    assert again.returncode == 1  # the corrupt file is tried again, and fails again
    got = lines(report.read_text())
    assert len(got) == 12  # appended to the first run's lines
    second = {os.path.basename(l["input"]): l["status"] for l in got[6:]}
    assert second.pop("corrupt.obj") == "failed"
    assert set(second.values()) == {"skipped"}
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == stamps


def test_batch_results_equal_single_runs_and_manifest_options_apply(tmp_path):
    manifest = tmp_path / "list.jsonl"
    manifest.write_text(
        "# per-item options, named as the long options\n"
        + json.dumps({"input": str(SCENES / "noisy-torus-64x32.obj"), "smoothing_length": 2})
        + "\n"
        + json.dumps({"input": str(SCENES / "torus-hole-64x32.obj"), "output": "closed.obj",
                      "fill_holes": True})
        + "\n"
    )
    result = batch("--manifest", manifest, "-o", tmp_path / "out", "-q")
    assert result.returncode == 0, result.stderr
    run_cli(SCENES / "noisy-torus-64x32.obj", "-o", tmp_path / "single.obj",
            "--smoothing-length", "2", "-q")
    assert (tmp_path / "out" / "noisy-torus-64x32.obj").read_bytes() == \
        (tmp_path / "single.obj").read_bytes()
    doc = meshfair.read(SCENES / "torus-hole-64x32.obj")
    vertices, faces, _ = meshfair.fill_holes(doc)
    closed = meshfair.read(tmp_path / "out" / "closed.obj")
    assert np.array_equal(closed.vertices, vertices) and np.array_equal(closed.faces, faces)
