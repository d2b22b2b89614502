//! numpy arrays in and out: `(n, 3)` float64 vertices and `(m, 3)` integer faces, checked
//! with the command line's messages; results handed to numpy without a copy.

use fair::mesh::validate::validate;
use fair::mesh::ValidationReport;
use fair::{TriMesh, Vec3};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// How meshes given as arrays are named in messages (a file's path takes this place on the
/// command line).
pub const SOURCE: &str = "mesh";

/// A mesh from `vertices` and `faces`, or from an object with `.vertices` and `.faces`
/// (a `trimesh.Trimesh`, a [`crate::Document`]) when `faces` is `None`. Checked like a file
/// the command reads: shape, non-finite coordinates, negative and out-of-range indices,
/// repeated vertices, no faces; returns the validation's warning counts too.
pub fn mesh_from(
    vertices: &Bound<'_, PyAny>,
    faces: Option<&Bound<'_, PyAny>>,
) -> PyResult<(TriMesh, ValidationReport)> {
    let (vertices, faces) = match faces {
        Some(f) => (vertices.clone(), f.clone()),
        None => {
            let (Ok(v), Ok(f)) = (vertices.getattr("vertices"), vertices.getattr("faces")) else {
                return Err(PyValueError::new_err(
                    "pass vertices and faces, or a mesh object with .vertices and .faces",
                ));
            };
            (v, f)
        }
    };
    let positions = read_vertices(&vertices)?;
    let faces = read_faces(&faces)?;
    let mesh = TriMesh::new(positions, faces);
    let report = validate(&mesh, SOURCE).map_err(crate::errors::to_py)?;
    Ok((mesh, report))
}

/// `x` as a C-contiguous, aligned array of `dtype`: `x` itself when it already is one,
/// otherwise a converted copy (`numpy.require`). Arrays unpickled from a byte stream (Dask
/// moves them so) may sit at a misaligned address, which a slice cannot view.
fn contiguous<'py>(x: &Bound<'py, PyAny>, dtype: &str) -> PyResult<Bound<'py, PyAny>> {
    let np = x.py().import("numpy")?;
    let requirements = vec!["C", "A"];
    np.call_method1("require", (x, np.getattr(dtype)?, requirements))
}

/// The shape of `numpy.asarray(x)`.
fn shape_of<'py>(x: &Bound<'py, PyAny>) -> PyResult<(Bound<'py, PyAny>, Vec<usize>)> {
    let np = x.py().import("numpy")?;
    let array = np.call_method1("asarray", (x,))?;
    let shape: Vec<usize> = array.getattr("shape")?.extract()?;
    Ok((array, shape))
}

fn require_n_by_3(what: &str, kind: &str, shape: &[usize]) -> PyResult<()> {
    if shape.len() != 2 || shape[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "{SOURCE}: {what} must be an (n, 3) array of {kind}, got shape {}",
            python_shape(shape)
        )));
    }
    Ok(())
}

/// A shape as Python prints it: `(4, 2)`, `(12,)`.
fn python_shape(shape: &[usize]) -> String {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    }
}

fn read_vertices(x: &Bound<'_, PyAny>) -> PyResult<Vec<Vec3>> {
    let (array, shape) = shape_of(x)
        .map_err(|e| PyValueError::new_err(format!("{SOURCE}: vertices are not an array: {e}")))?;
    require_n_by_3("vertices", "float64", &shape)?;
    let array = contiguous(&array, "float64")
        .map_err(|e| PyValueError::new_err(format!("{SOURCE}: vertices are not numbers: {e}")))?;
    let array: PyReadonlyArray2<f64> = array.extract()?;
    let flat = array
        .as_slice()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(flat
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect())
}

fn read_faces(x: &Bound<'_, PyAny>) -> PyResult<Vec<[usize; 3]>> {
    let (array, shape) = shape_of(x)
        .map_err(|e| PyValueError::new_err(format!("{SOURCE}: faces are not an array: {e}")))?;
    require_n_by_3("faces", "integers", &shape)?;
    let kind: String = array.getattr("dtype")?.getattr("kind")?.extract()?;
    match kind.as_str() {
        "u" => {
            let array: PyReadonlyArray2<u64> = contiguous(&array, "uint64")?.extract()?;
            let flat = array
                .as_slice()
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            Ok(flat
                .chunks_exact(3)
                .map(|c| [c[0], c[1], c[2]].map(|v| usize::try_from(v).unwrap_or(usize::MAX)))
                .collect())
        }
        "i" => {
            let array: PyReadonlyArray2<i64> = contiguous(&array, "int64")?.extract()?;
            let flat = array
                .as_slice()
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            if let Some(k) = flat.iter().position(|&v| v < 0) {
                return Err(PyValueError::new_err(format!(
                    "{SOURCE}: face {} refers to vertex {}, a negative index",
                    k / 3,
                    flat[k]
                )));
            }
            Ok(flat
                .chunks_exact(3)
                .map(|c| [c[0] as usize, c[1] as usize, c[2] as usize])
                .collect())
        }
        _ => Err(PyValueError::new_err(format!(
            "{SOURCE}: faces must be an (n, 3) array of integers, got dtype kind '{kind}'"
        ))),
    }
}

/// `points` as an `(n, 3)` float64 array that owns the buffer (no copy).
pub fn vec3_array<'py>(py: Python<'py>, points: Vec<Vec3>) -> PyResult<Bound<'py, PyAny>> {
    let n = points.len();
    let flat = flatten_vec3(points);
    let array = PyArray1::from_vec(py, flat);
    Ok(array.reshape([n, 3])?.into_any())
}

/// `faces` as an `(m, 3)` int64 array (the dtype trimesh uses).
pub fn faces_array<'py>(py: Python<'py>, faces: &[[usize; 3]]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<i64> = faces.iter().flatten().map(|&v| v as i64).collect();
    let array = PyArray1::from_vec(py, flat);
    Ok(array.reshape([faces.len(), 3])?.into_any())
}

// A `Vec3` (nalgebra's `Vector3<f64>`, a `#[repr(C)]` matrix over `[[f64; 3]; 1]`) is three
// packed f64: the buffer of a `Vec<Vec3>` is the buffer of a `Vec<f64>` three times as long.
const _: () = assert!(std::mem::size_of::<Vec3>() == 3 * std::mem::size_of::<f64>());
const _: () = assert!(std::mem::align_of::<Vec3>() == std::mem::align_of::<f64>());

/// Reinterpret the buffer of `points` as its coordinates, x y z per point.
fn flatten_vec3(points: Vec<Vec3>) -> Vec<f64> {
    let mut points = std::mem::ManuallyDrop::new(points);
    let (ptr, len, cap) = (points.as_mut_ptr(), points.len(), points.capacity());
    // SAFETY: Vec3 has the size and alignment of [f64; 3] (asserted above) and no padding,
    // so the allocation holds 3·len initialised f64 within a capacity of 3·cap f64, with
    // the same layout the allocator was given; `points` is not dropped.
    unsafe { Vec::from_raw_parts(ptr.cast::<f64>(), 3 * len, 3 * cap) }
}
