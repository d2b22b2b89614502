"""The Python API against the `fair` command: same results bit for bit, same report keys,
the command's messages for bad arrays, the GIL released, Ctrl-C honoured."""

import _thread
import threading
import time

import numpy as np
import pytest

import meshfair
from conftest import FAIR_SCENES, FILL_SCENES, cli_json, run_cli

# Keys whose values are wall-clock measurements (they differ between any two runs).
TIMED = {"seconds", "timings", "phase_seconds"}


def bits(a):
    """The exact bit patterns of a float64 array (so -0.0 != 0.0 and NaN == NaN)."""
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def assert_same_report(python, cli, ignore=()):
    assert set(python) == set(cli)
    for key in set(cli) - TIMED - set(ignore):
        assert python[key] == cli[key], key


def strip_seconds(report):
    """A fill report without its timings (top level and per hole)."""
    out = {k: v for k, v in report.items() if k not in TIMED}
    out["holes"] = [{k: v for k, v in h.items() if k not in TIMED} for h in report["holes"]]
    return out


@pytest.mark.parametrize("name", FAIR_SCENES)
@pytest.mark.parametrize("options", [{}, {"smoothing_length": 2.0}, {"converge": True, "steps": 5}])
def test_fair_equals_the_cli_bit_for_bit(scene, tmp_path, name, options):
    out = tmp_path / name
    flags = []
    for key, value in options.items():
        flags += [f"--{key.replace('_', '-')}"] + ([] if value is True else [value])
    cli_report = cli_json(scene(name), "-o", out, *flags)
    doc = meshfair.read(scene(name))
    vertices, report = meshfair.fair(doc.vertices, doc.faces, **options)
    assert vertices.shape == doc.vertices.shape and vertices.dtype == np.float64
    assert np.array_equal(bits(vertices), bits(meshfair.read(out).vertices))
    assert_same_report(report, cli_report)


@pytest.mark.parametrize("name", FILL_SCENES)
def test_fill_equals_the_cli_bit_for_bit(scene, tmp_path, name):
    out = tmp_path / name
    cli_report = cli_json(scene(name), "-o", out, "--fill-holes")
    doc = meshfair.read(scene(name))
    vertices, faces, report = meshfair.fill_holes(doc.vertices, doc.faces)
    written = meshfair.read(out)
    assert report["holes_filled"] >= 1
    assert len(vertices) > len(doc.vertices)
    assert np.array_equal(bits(vertices[: len(doc.vertices)]), bits(doc.vertices))
    assert np.array_equal(bits(vertices), bits(written.vertices))
    assert np.array_equal(faces, written.faces)
    assert set(report) == set(cli_report)
    assert strip_seconds(report) == strip_seconds(cli_report)


@pytest.mark.parametrize("name", FILL_SCENES)
def test_the_linear_fill_without_continuation_equals_the_cli(scene, tmp_path, name):
    out = tmp_path / name
    cli_json(scene(name), "-o", out, "--fill-holes", "--no-hole-continuation")
    doc = meshfair.read(scene(name))
    vertices, faces, _ = meshfair.fill_holes(doc.vertices, doc.faces, no_hole_continuation=True)
    continued, _, _ = meshfair.fill_holes(doc.vertices, doc.faces)
    written = meshfair.read(out)
    assert np.array_equal(bits(vertices), bits(written.vertices))
    assert np.array_equal(faces, written.faces)
    # The continuation moves the new vertices, never the input's.
    n = len(doc.vertices)
    assert np.array_equal(bits(continued[:n]), bits(vertices[:n]))
    assert not np.array_equal(bits(continued[n:]), bits(vertices[n:]))


def test_written_through_the_document_equals_the_cli_output_byte_for_byte(scene, tmp_path):
    # An OBJ with texture coordinates: the document keeps them.
    lines = scene("noisy-sphere-4.obj").read_text().splitlines()
    vs = [l for l in lines if l.startswith("v ")]
    fs = [l.split()[1:] for l in lines if l.startswith("f ")]
    textured = tmp_path / "textured.obj"
    uv = [f"vt {i / len(vs):.6f} 0.5" for i in range(len(vs))]
    faces = ["f " + " ".join(f"{c}/{c}" for c in f) for f in fs]
    textured.write_text("\n".join(vs + uv + faces) + "\n")
    run_cli(textured, "-o", tmp_path / "cli.obj", "--smoothing-length", "1", "-q")
    doc = meshfair.read(textured)
    vertices, _ = meshfair.fair(doc, smoothing_length=1.0)
    warnings = meshfair.write(tmp_path / "py.obj", vertices, doc.faces, document=doc)
    assert warnings == []
    written = (tmp_path / "py.obj").read_bytes()
    assert written == (tmp_path / "cli.obj").read_bytes()
    assert written.count(b"\nvt ") == len(vs)


def test_energy_and_info_equal_the_cli(scene):
    path = scene("torus-64x32.obj")
    doc = meshfair.read(path)
    w, vectors, report = meshfair.energy(doc, laplacian="hp-sym", mass="consistent")
    cli = cli_json("energy", path, "--laplacian", "hp-sym", "--mass", "consistent")
    assert w == cli["willmore_energy"]
    assert vectors.shape == (len(doc.vertices), 3)
    assert_same_report(report, cli, ignore={"file"})
    assert report["file"] is None
    info = meshfair.info(doc)
    assert info == cli_json("info", path)
    in_memory = meshfair.info(doc.vertices, doc.faces)
    assert in_memory["file"] is None and in_memory["genus"] == 1


def test_a_trimesh_is_taken_as_it_is(scene):
    trimesh = pytest.importorskip("trimesh")
    doc = meshfair.read(scene("noisy-torus-64x32.obj"))
    mesh = trimesh.Trimesh(doc.vertices, doc.faces, process=False)
    from_trimesh, _ = meshfair.fair(mesh, smoothing_length=1.5)
    from_arrays, _ = meshfair.fair(doc.vertices, doc.faces, smoothing_length=1.5)
    assert np.array_equal(bits(from_trimesh), bits(from_arrays))


def test_inputs_are_not_modified_and_other_layouts_give_the_same_result(scene):
    doc = meshfair.read(scene("noisy-sphere-4.obj"))
    v, f = doc.vertices, doc.faces
    before = v.copy()
    expected, _ = meshfair.fair(v, f)
    assert np.array_equal(bits(v), bits(before))
    fortran, _ = meshfair.fair(np.asfortranarray(v), f.astype(np.uint32))
    as_lists, _ = meshfair.fair(v.tolist(), f.tolist())
    # Misaligned (as arrays unpickled from a byte stream can be): taken through a copy.
    raw = np.zeros(v.nbytes + 1, dtype=np.uint8)
    misaligned = raw[1:].view(np.float64).reshape(v.shape)
    misaligned[:] = v
    assert not misaligned.flags["ALIGNED"]
    shifted, _ = meshfair.fair(misaligned, f)
    assert np.array_equal(bits(shifted), bits(expected))
    assert np.array_equal(bits(fortran), bits(expected))
    assert np.array_equal(bits(as_lists), bits(expected))


def tetrahedron():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
    f = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]], dtype=np.int64)
    return v, f


@pytest.mark.parametrize("function", [meshfair.fair, meshfair.fill_holes, meshfair.energy, meshfair.info])
def test_bad_arrays_raise_value_error_with_the_cli_messages(function):
    v, f = tetrahedron()
    nan = v.copy()
    nan[2, 1] = np.nan
    out_of_range = f.copy()
    out_of_range[3, 2] = 4
    negative = f.copy()
    negative[1, 0] = -1
    cases = [
        (v[:, :2], f, "mesh: vertices must be an (n, 3) array of float64, got shape (4, 2)"),
        (v, f.ravel(), "mesh: faces must be an (n, 3) array of integers, got shape (12,)"),
        (v, f.astype(np.float64), "mesh: faces must be an (n, 3) array of integers, got dtype kind 'f'"),
        (nan, f, "mesh: vertex 2 has a non-finite coordinate (0, NaN, 0)"),
        (v, out_of_range, "mesh: face 3 refers to vertex 4, but there are only 4 vertices"),
        (v, negative, "mesh: face 1 refers to vertex -1, a negative index"),
        (v, f[:0], "mesh: 4 vertices but no faces"),
    ]
    for vertices, faces, message in cases:
        with pytest.raises(ValueError) as e:
            function(vertices, faces)
        assert str(e.value) == message


def test_bad_options_are_refused():
    v, f = tetrahedron()
    with pytest.raises(TypeError, match="unknown option 'smoothing'"):
        meshfair.fair(v, f, smoothing=2)
    with pytest.raises(ValueError, match="--tau must be positive"):
        meshfair.fair(v, f, tau=-1.0, converge=True)
    with pytest.raises(ValueError, match="invalid value 'round' for '--energy'"):
        meshfair.fair(v, f, energy="round")
    with pytest.raises(ValueError, match="cannot be used with"):
        meshfair.fair(v, f, radius=0.1, radius_scale=2.0)


def test_two_threads_fair_in_parallel(scene):
    doc = meshfair.read(scene("noisy-sphere-4.obj"))
    v, f = doc.vertices, doc.faces
    options = dict(converge=True, tol=0.0, steps=30)
    barrier = threading.Barrier(2)
    intervals = []

    def work():
        barrier.wait()
        _, report = meshfair.fair(v, f, **options)
        end = time.perf_counter()
        # The flow's own time ends just before the call returns: its interval.
        intervals.append((end - report["seconds"], end))

    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    (s1, e1), (s2, e2) = intervals
    overlap = min(e1, e2) - max(s1, s2)
    shortest = min(e1 - s1, e2 - s2)
    # Run one after the other (the GIL held), the flows would not overlap at all.
    assert overlap > 0.5 * shortest, intervals


def test_keyboard_interrupt_stops_a_long_fairing(scene):
    doc = meshfair.read(scene("noisy-sphere-4.obj"))
    # Without the interrupt this runs until its 30 s limit.
    options = dict(converge=True, tol=0.0, steps=10**6, time_limit=30.0)
    timer = threading.Timer(0.5, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        meshfair.fair(doc, **options)
    elapsed = time.perf_counter() - start
    timer.cancel()
    assert elapsed < 10.0, elapsed
    # The module still works afterwards.
    vertices, _ = meshfair.fair(doc)
    assert vertices.shape == doc.vertices.shape


def test_output_arrays_own_their_buffers(scene):
    doc = meshfair.read(scene("torus-hole-64x32.obj"))
    vertices, faces, _ = meshfair.fill_holes(doc)
    for array in (vertices, faces):
        assert array.flags["C_CONTIGUOUS"] and array.flags["WRITEABLE"]
    assert faces.dtype == np.int64
    _, vectors, _ = meshfair.energy(doc)
    # The (n, 3) view is over the buffer the library computed (handed over, not copied).
    assert vectors.base is not None and vectors.base.shape == (3 * len(doc.vertices),)
