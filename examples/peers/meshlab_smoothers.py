"""MeshLab's smoothers (pymeshlab) on meshes given as raw arrays, for examples/denoise_real.rs.

Usage: python3 meshlab_smoothers.py JOBS.json
JOBS.json: [{"vertices": "IN.f64", "faces": "IN.u32", "out": "PREFIX"}, ...], vertices as
little-endian float64 (n, 3), faces as little-endian uint32 (m, 3). For each job and each
smoother S it writes PREFIX.S.f64 (the smoothed vertices, same order) and prints one JSON
line {"job": i, "smoother": S, "seconds": t} (the filter call alone, no I/O).
Exit 3 when pymeshlab is missing.
"""
import json
import sys
import time

import numpy as np

try:
    import pymeshlab
except ImportError:
    print("pymeshlab is not installed (pip install pymeshlab)", file=sys.stderr)
    sys.exit(3)

SMOOTHERS = {
    "taubin10": lambda ms: ms.apply_coord_taubin_smoothing(stepsmoothnum=10),
    "taubin30": lambda ms: ms.apply_coord_taubin_smoothing(stepsmoothnum=30),
    "taubin100": lambda ms: ms.apply_coord_taubin_smoothing(stepsmoothnum=100),
    "hc-laplacian": lambda ms: ms.apply_coord_hc_laplacian_smoothing(),
}


def main():
    jobs = json.load(open(sys.argv[1]))
    for i, job in enumerate(jobs):
        v = np.fromfile(job["vertices"], dtype="<f8").reshape(-1, 3)
        f = np.fromfile(job["faces"], dtype="<u4").reshape(-1, 3).astype(np.int32)
        for name, run in SMOOTHERS.items():
            ms = pymeshlab.MeshSet()
            ms.add_mesh(pymeshlab.Mesh(vertex_matrix=v, face_matrix=f))
            t = time.perf_counter()
            run(ms)
            seconds = time.perf_counter() - t
            out = ms.current_mesh().vertex_matrix()
            if out.shape != v.shape:
                print(f"{name} changed the vertex count", file=sys.stderr)
                sys.exit(1)
            np.ascontiguousarray(out, dtype="<f8").tofile(f"{job['out']}.{name}.f64")
            print(json.dumps({"job": i, "smoother": name, "seconds": seconds}), flush=True)


if __name__ == "__main__":
    main()
