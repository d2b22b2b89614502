//! `meshfair`: the Python package of the `fair` crate (consistent Willmore fairing and
//! hole filling of triangle meshes).
//!
//! Every function takes `(vertices, faces)` as numpy arrays (`(n, 3)` float64, `(m, 3)`
//! integers) or one object with `.vertices` and `.faces` (a `trimesh.Trimesh`, a
//! [`Document`]), and options named as the command line's long options
//! (`--smoothing-length 2` is `smoothing_length=2`). The work runs through
//! [`fair::pipeline`], the code the command runs, so results are the command's bit for bit,
//! and reports are the dicts of its `--json`. The GIL is released while the work runs;
//! Ctrl-C stops it (`KeyboardInterrupt`); bad input raises `ValueError` with the command's
//! message. docs/python.md has the API against the command line.

mod arrays;
mod errors;
mod options;
mod work;

use arrays::{faces_array, mesh_from, vec3_array};
use errors::{json_to_py, to_py};
use fair::flow::Interrupt;
use fair::holes::fill_holes as fill_mesh;
use fair::io::document::{read_document, ReadOptions};
use fair::mesh::validate::{repair, RepairOptions};
use fair::mesh::Topology;
use fair::pipeline::{energy_json, fair_mesh, info_json, EnergyOutputs, Source};
use options::Kwargs;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::path::PathBuf;
use std::time::Instant;

/// `fair(vertices, faces=None, **options) -> (vertices, report)`: `fair IN -o OUT`.
///
/// Without options the mesh is denoised; a Willmore-flow option (`smoothing_length`,
/// `converge`, `fix`, `region`, `energy`, `method`, `no_linear_step`) runs the flow, as on
/// the command line. Returns the new vertices (same order; the faces are unchanged) and
/// the `--json` report as a dict.
#[pyfunction]
#[pyo3(name = "fair", signature = (vertices, faces=None, **options))]
fn fair_mesh_py<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let start = Instant::now();
    let kw = Kwargs::new(options, options::FAIR, "fair")?;
    let (mesh, _) = mesh_from(vertices, faces)?;
    let settings = options::fair_settings(&kw, mesh.num_vertices())?;
    let interrupt = Interrupt::new();
    let run = || fair_mesh(mesh, &settings, Some(interrupt.clone()), Some(start));
    let (done, report) = work::run(py, &interrupt, run)?.map_err(to_py)?;
    let vertices = vec3_array(py, done.mesh.positions)?;
    PyTuple::new(py, [vertices, json_to_py(py, &report)?])
}

/// `fill_holes(vertices, faces=None, **options) -> (vertices, faces, report)`:
/// `fair IN -o OUT --fill-holes`. The input vertices come first, bitwise unchanged; new
/// vertices and faces are appended.
#[pyfunction]
#[pyo3(signature = (vertices, faces=None, **options))]
fn fill_holes<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let kw = Kwargs::new(options, options::FILL, "fill_holes")?;
    let (mut mesh, _) = mesh_from(vertices, faces)?;
    let interrupt = Interrupt::new();
    let mut fill_options = options::fill_options(&kw)?;
    fill_options.interrupt = Some(interrupt.clone());
    let run = || fill_mesh(&mut mesh, &fill_options).map(|r| r.to_json());
    let report = work::run(py, &interrupt, run)?.map_err(to_py)?;
    let faces = faces_array(py, &mesh.faces)?;
    let vertices = vec3_array(py, mesh.positions)?;
    PyTuple::new(py, [vertices, faces, json_to_py(py, &report)?])
}

/// `energy(vertices, faces=None, **options) -> (willmore_energy, mean_curvature_vectors,
/// report)`: `fair energy`. The mean curvature vectors 𝐇 = LX are an `(n, 3)` array.
#[pyfunction]
#[pyo3(signature = (vertices, faces=None, **options))]
fn energy<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let kw = Kwargs::new(options, options::ENERGY, "energy")?;
    let (mut mesh, _) = mesh_from(vertices, faces)?;
    let (settings, repair_first) = options::energy_settings(&kw)?;
    let run = || {
        if repair_first {
            repair(&mut mesh, RepairOptions::all());
        }
        let result = fair::pipeline::energy(&mesh, &settings)?;
        let report = energy_json(&mesh, &result, &settings.radius, &EnergyOutputs::default());
        Ok::<_, fair::Error>((result, report))
    };
    let (result, report) = work::run(py, &Interrupt::new(), run)?.map_err(to_py)?;
    let w = result.energy.into_pyobject(py)?.into_any();
    let vectors = vec3_array(py, result.curvature.vectors)?;
    PyTuple::new(py, [w, vectors, json_to_py(py, &report)?])
}

/// `info(vertices, faces=None) -> dict`: `fair info --json` (counts, topology, quality,
/// size). For a [`Document`] the file's name and weld counts are filled in.
#[pyfunction]
#[pyo3(signature = (vertices, faces=None))]
fn info<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (mesh, validation) = mesh_from(vertices, faces)?;
    let source = match vertices.cast::<Document>() {
        Ok(doc) if faces.is_none() => doc.get().source(),
        _ => Source::memory(&mesh),
    };
    let report = py.detach(|| {
        let topology = Topology::build(&mesh);
        info_json(&mesh, &topology, &validation, &source)
    });
    json_to_py(py, &report)
}

/// A mesh file as read by [`read`]: the welded mesh (`vertices`, `faces`) and what the file
/// holds besides (texture coordinates, normals, colours, materials, properties), which
/// [`write`] with `document=` writes back (docs/formats.md).
#[pyclass(module = "meshfair", frozen)]
struct Document {
    inner: fair::io::document::Document,
    warnings: Vec<String>,
}

impl Document {
    fn source(&self) -> Source {
        Source {
            file: Some(self.inner.path.display().to_string()),
            file_vertices: self.inner.file_positions().len(),
            welded_vertices: self.inner.weld.num_merged(),
        }
    }
}

#[pymethods]
impl Document {
    /// The welded vertices, `(n, 3)` float64 (a new array each time).
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        vec3_array(py, self.inner.mesh.positions.clone())
    }

    /// The triangles, `(m, 3)` int64 (polygons fan-triangulated).
    #[getter]
    fn faces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        faces_array(py, &self.inner.mesh.faces)
    }

    /// The file it was read from.
    #[getter]
    fn path(&self) -> String {
        self.inner.path.display().to_string()
    }

    /// The file's format (`OBJ`, `PLY`, `OFF`, `STL`, `glTF`, `GLB`).
    #[getter]
    fn format(&self) -> &'static str {
        self.inner.format.name()
    }

    /// The reader's warnings (zero-area or duplicate faces, unreferenced vertices), as the
    /// command prints them.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    /// Write `vertices` (and `faces`; the document's own when `None`) through this
    /// document: see [`write`].
    #[pyo3(signature = (path, vertices, faces=None))]
    fn write(
        &self,
        py: Python<'_>,
        path: PathBuf,
        vertices: &Bound<'_, PyAny>,
        faces: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<String>> {
        let (mesh, _) = match faces {
            Some(f) => mesh_from(vertices, Some(f))?,
            None if vertices.hasattr("faces")? => mesh_from(vertices, None)?,
            None => mesh_from(vertices, Some(&self.faces(py)?))?,
        };
        py.detach(|| self.inner.write(&path, &mesh)).map_err(to_py)
    }

    fn __repr__(&self) -> String {
        format!(
            "<meshfair.Document {} ({}, {} vertices, {} faces)>",
            self.inner.path.display(),
            self.inner.format.name(),
            self.inner.mesh.num_vertices(),
            self.inner.mesh.num_faces()
        )
    }
}

/// `read(path, weld_tolerance=None) -> Document`: read a mesh file (OBJ, PLY, OFF, STL,
/// glTF/GLB) as the command does, welding vertex copies split for their attributes.
#[pyfunction]
#[pyo3(signature = (path, weld_tolerance=None))]
fn read(py: Python<'_>, path: PathBuf, weld_tolerance: Option<f64>) -> PyResult<Document> {
    let options = ReadOptions { weld_tolerance };
    let (inner, report) = py
        .detach(|| read_document(&path, &options))
        .map_err(to_py)?;
    Ok(Document {
        inner,
        warnings: report.warnings(),
    })
}

/// `write(path, vertices, faces=None, document=None) -> list[str]`: write a mesh
/// atomically (format by extension). With `document` (from [`read`]) the result of
/// fairing or filling that document's mesh is written through it, keeping the file's
/// attributes; returns the warnings (data the output format cannot keep).
#[pyfunction]
#[pyo3(signature = (path, vertices, faces=None, document=None))]
fn write(
    py: Python<'_>,
    path: PathBuf,
    vertices: &Bound<'_, PyAny>,
    faces: Option<&Bound<'_, PyAny>>,
    document: Option<&Bound<'_, Document>>,
) -> PyResult<Vec<String>> {
    if let Some(doc) = document {
        return doc.get().write(py, path, vertices, faces);
    }
    let (mesh, _) = mesh_from(vertices, faces)?;
    py.detach(|| fair::io::write_mesh(&path, &mesh))
        .map_err(to_py)?;
    Ok(Vec::new())
}

/// The module `meshfair`.
#[pymodule]
fn meshfair(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(fair_mesh_py, m)?)?;
    m.add_function(wrap_pyfunction!(fill_holes, m)?)?;
    m.add_function(wrap_pyfunction!(energy, m)?)?;
    m.add_function(wrap_pyfunction!(info, m)?)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(write, m)?)?;
    m.add_class::<Document>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("FAIR_OPTIONS", options::FAIR.to_vec())?;
    m.add("FILL_OPTIONS", options::FILL.to_vec())?;
    m.add("ENERGY_OPTIONS", options::ENERGY.to_vec())?;
    Ok(())
}
