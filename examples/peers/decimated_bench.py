#!/usr/bin/env python3
"""The default `fair IN -o OUT` on decimated real meshes, beside MeshLab's Taubin.

Irregular tessellations the benchmark (`cargo run --release --example denoise_real`) does
not have: each mesh of `../shared/meshes` is decimated with pymeshlab's quadric edge
collapse (as a user would decimate a scan before fairing it), seeded uniform noise of
±a mean edge lengths ē is added along the vertex normals, and the noisy mesh is denoised
by the given `fair` binary and by MeshLab's Taubin (10, 30, 100 steps; the best by RMS).
Distances: every vertex to the decimated clean mesh (trimesh, exact point–triangle), in ē.

    python3 examples/peers/decimated_bench.py target/release/fair \\
        [--meshes rocker-arm:3000,fandisk:3000:keep] [--noise 0.3,1.0] [--folder DIR]

A mesh `name:faces` is decimated to about that many vertices (2× the faces); `:keep` uses
planar quadrics and keeps the topology (the quadric optimum of a flat region can otherwise
lie far outside a CAD part). Needs pymeshlab, trimesh and numpy.

    python3 examples/peers/decimated_bench.py --write-decimated DIR

writes the decimated copies of the hole benchmark's six closed meshes (`:keep`) under
their own names, for `FAIR_TEST_MESHES=DIR cargo run --release --example
holes_real` (docs/holes.md, thirteenth round).
"""

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pymeshlab
import trimesh

DEFAULT_MESHES = "rocker-arm:3000,bob_tri:2000,spot:1500,fertility:3000,fandisk:3000:keep"


def read_obj(path):
    """Positions and triangles of an OBJ (polygons fanned), without its texture
    coordinates: pymeshlab splits the mesh at UV seams when it reads them, and the seams
    then stop the decimation."""
    positions, faces = [], []
    for line in open(path):
        if line.startswith("v "):
            positions.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            idx = [int(t.split("/")[0]) for t in line.split()[1:]]
            idx = [i - 1 if i > 0 else len(positions) + i for i in idx]
            faces.extend([idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1))
    return np.array(positions, dtype=float), np.array(faces, dtype=np.int32)


def decimate(source, vertices, keep, out):
    """Quadric edge collapse of `source` to about `vertices` vertices, written to `out`.

    `keep` asks for planar quadrics and preserved topology. (Until 2026-12-24 it also
    turned off the optimal placement and set the quality threshold to 0, and the mesh was
    read with its texture coordinates; either of those stops pymeshlab 2025.7's collapse
    early, so the "decimated" meshes kept 75-98 % of their vertices: spot 2,505 of 2,930
    for a target of 1,200.)"""
    ms = pymeshlab.MeshSet()
    positions, faces = read_obj(source)
    ms.add_mesh(pymeshlab.Mesh(positions, faces))
    ms.meshing_decimation_quadric_edge_collapse(
        targetfacenum=2 * vertices,
        preservenormal=True,
        planarquadric=keep,
        preservetopology=keep,
    )
    m = ms.current_mesh()
    result = trimesh.Trimesh(m.vertex_matrix(), m.face_matrix(), process=False)
    result.export(str(out))
    return result


def distances(clean, points, edge):
    _, d, _ = trimesh.proximity.closest_point(clean, points)
    d = d / edge
    return float(np.sqrt((d**2).mean())), float(d.max())


def best_taubin(noisy_path, clean, edge):
    best = None
    for steps in (10, 30, 100):
        ms = pymeshlab.MeshSet()
        ms.load_new_mesh(str(noisy_path))
        ms.apply_coord_taubin_smoothing(stepsmoothnum=steps)
        rms, top = distances(clean, ms.current_mesh().vertex_matrix(), edge)
        if best is None or rms < best[0]:
            best = (rms, top, steps)
    return best


HOLE_MESHES = "spot:1200,armadillo:8000,fertility:3000,rocker-arm:3000,bob_tri:2000,fandisk:2500"


def write_decimated(folder, out):
    out.mkdir(parents=True, exist_ok=True)
    for spec in HOLE_MESHES.split(","):
        name, vertices = spec.split(":")
        m = decimate(Path(folder) / f"{name}.obj", int(vertices), True, out / f"{name}.obj")
        print(f"{out / name}.obj: {len(m.vertices)} vertices")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("fair", nargs="?")
    p.add_argument("--write-decimated", metavar="DIR")
    p.add_argument("--meshes", default=DEFAULT_MESHES)
    p.add_argument("--noise", default="0.3,1.0")
    p.add_argument("--folder", default=str(Path(__file__).resolve().parents[3] / "shared/meshes"))
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    if a.write_decimated:
        return write_decimated(a.folder, Path(a.write_decimated))
    if not a.fair:
        p.error("the fair binary to run is required")
    work = Path(tempfile.mkdtemp(prefix="decimated_bench_"))
    print("| mesh | vertices | noise | noisy RMS | fair RMS / max | best Taubin RMS / max | fair ÷ Taubin | gauge | move bound ē |")
    print("|---|---|---|---|---|---|---|---|---|")
    for spec in a.meshes.split(","):
        name, faces, *flags = spec.split(":")
        clean_path = work / f"{name}_{faces}.obj"
        clean = decimate(Path(a.folder) / f"{name}.obj", int(faces), "keep" in flags, clean_path)
        edge = clean.edges_unique_length.mean()
        for amp in (float(x) for x in a.noise.split(",")):
            rng = np.random.default_rng(a.seed)
            t = rng.uniform(-amp, amp, len(clean.vertices)) * edge
            noisy = clean.vertices + t[:, None] * clean.vertex_normals
            noisy_path, out_path = work / f"noisy_{name}.obj", work / f"fair_{name}.obj"
            trimesh.Trimesh(noisy, clean.faces, process=False).export(str(noisy_path))
            run = subprocess.run(
                [a.fair, str(noisy_path), "-o", str(out_path), "--quiet", "--json"],
                capture_output=True,
                text=True,
            )
            noisy_rms = distances(clean, noisy, edge)[0]
            if run.returncode != 0:
                print(f"| {name} | {len(clean.vertices)} | ±{amp} | {noisy_rms:.3f} | exit {run.returncode}: {run.stderr.strip()[:80]} | | | | |")
                continue
            plan = json.loads(run.stdout)["denoise"]
            rms, top = distances(clean, trimesh.load(str(out_path), process=False).vertices, edge)
            t_rms, t_top, steps = best_taubin(noisy_path, clean, edge)
            print(
                f"| {name} | {len(clean.vertices)} | ±{amp} | {noisy_rms:.3f} | {rms:.3f} / {top:.2f} | "
                f"taubin{steps} {t_rms:.3f} / {t_top:.2f} | {rms / t_rms:.2f} | "
                f"{plan['noise_gauge']:.3f} | {plan.get('move_bound', float('nan')):.2f} |"
            )
            sys.stdout.flush()


if __name__ == "__main__":
    main()
