"""The distributed path: a `distributed.Client` on a LocalCluster of 2 worker processes
maps the Python API over meshes; the results equal the command's bit for bit."""

import time

import numpy as np
import pytest

import meshfair
from conftest import FAIR_SCENES, FILL_SCENES, SCENES, cli_json

distributed = pytest.importorskip("distributed")


def fair_file(path, **options):
    """One task: read on the worker, fair, return the arrays and the report."""
    doc = meshfair.read(path)
    vertices, report = meshfair.fair(doc.vertices, doc.faces, **options)
    return vertices, report


def test_dask_local_cluster_maps_fair_and_fill(tmp_path):
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        start = time.perf_counter()
        paths = [str(SCENES / n) for n in FAIR_SCENES]
        faired = client.gather(client.map(fair_file, paths, smoothing_length=2.0))
        docs = [meshfair.read(SCENES / n) for n in FILL_SCENES]
        filled = client.gather(client.map(meshfair.fill_holes, [d.vertices for d in docs],
                                          [d.faces for d in docs]))
        elapsed = time.perf_counter() - start
        workers = {w for w in client.run(lambda: 1)}
    assert len(workers) == 2
    for name, (vertices, report) in zip(FAIR_SCENES, faired):
        out = tmp_path / name
        cli = cli_json(SCENES / name, "-o", out, "--smoothing-length", "2")
        assert np.array_equal(vertices.view(np.uint64), meshfair.read(out).vertices.view(np.uint64))
        assert report["final_energy"] == cli["final_energy"]
    for name, (vertices, faces, report) in zip(FILL_SCENES, filled):
        out = tmp_path / ("filled-" + name)
        cli = cli_json(SCENES / name, "-o", out, "--fill-holes")
        written = meshfair.read(out)
        assert np.array_equal(vertices.view(np.uint64), written.vertices.view(np.uint64))
        assert np.array_equal(faces, written.faces)
        assert report["holes_filled"] == cli["holes_filled"]
    print(f"dask: {len(faired)} fair + {len(filled)} fill tasks on 2 workers in {elapsed:.2f} s")
