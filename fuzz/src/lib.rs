//! Shared parts of the reader fuzz targets: a heap limit that turns any runaway
//! allocation into a crash (even one whose pages are never touched, which an RSS limit
//! alone would miss), and the checks every successful read must pass.

use fair::TriMesh;
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// Live heap bytes above which the process aborts: a reader must refuse a header that
/// claims more than the input can hold instead of reserving it.
pub const HEAP_LIMIT: usize = 1 << 31; // 2 GiB, as -rss_limit_mb=2048

/// The system allocator with a live-bytes counter and a hard limit.
pub struct LimitedAlloc;

static LIVE: AtomicUsize = AtomicUsize::new(0);

fn over_limit(size: usize) -> ! {
    // Formatting integers to stderr (unbuffered) does not allocate.
    eprintln!(
        "==fuzz== heap limit: an allocation of {size} bytes would bring the live heap over \
         {HEAP_LIMIT} bytes"
    );
    std::process::abort()
}

unsafe impl GlobalAlloc for LimitedAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let before = LIVE.fetch_add(layout.size(), Ordering::Relaxed);
        if before.saturating_add(layout.size()) > HEAP_LIMIT {
            over_limit(layout.size());
        }
        System.alloc(layout)
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let before = LIVE.fetch_add(layout.size(), Ordering::Relaxed);
        if before.saturating_add(layout.size()) > HEAP_LIMIT {
            over_limit(layout.size());
        }
        System.alloc_zeroed(layout)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        System.dealloc(ptr, layout)
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > layout.size() {
            let grow = new_size - layout.size();
            let before = LIVE.fetch_add(grow, Ordering::Relaxed);
            if before.saturating_add(grow) > HEAP_LIMIT {
                over_limit(new_size);
            }
        } else {
            LIVE.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
        }
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static ALLOC: LimitedAlloc = LimitedAlloc;

/// What every mesh a reader returns must satisfy: finite positions, indices in range,
/// three distinct vertices per face. Then it goes through validation, as `read_mesh` does.
pub fn check(mesh: &TriMesh, source: &str) {
    let n = mesh.positions.len();
    for (v, p) in mesh.positions.iter().enumerate() {
        assert!(
            p.x.is_finite() && p.y.is_finite() && p.z.is_finite(),
            "{source}: vertex {v} is not finite: {p:?}"
        );
    }
    for (f, &[a, b, c]) in mesh.faces.iter().enumerate() {
        assert!(
            a < n && b < n && c < n,
            "{source}: face {f} ({a} {b} {c}) out of range ({n} vertices)"
        );
        assert!(
            a != b && b != c && c != a,
            "{source}: face {f} ({a} {b} {c}) repeats a vertex"
        );
    }
    let _ = fair::mesh::validate::validate(mesh, source);
}

/// A folder that exists and stays empty, for the glTF reader's external buffers.
pub fn empty_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("fair-fuzz-empty-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create the empty folder");
        dir
    })
}

/// The extensions `read_mesh` dispatches on, chosen by the first input byte.
pub const EXTENSIONS: [&str; 6] = ["obj", "ply", "off", "stl", "gltf", "glb"];

/// Write `data` to a file of this process (`fuzz.<ext>` in its own folder) and return it.
pub fn input_file(ext: &str, data: &[u8]) -> PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    let dir = DIR.get_or_init(|| {
        let base = Path::new("/dev/shm");
        let base = if base.is_dir() {
            base.to_path_buf()
        } else {
            std::env::temp_dir()
        };
        let dir = base.join(format!("fair-fuzz-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create the input folder");
        dir
    });
    let path = dir.join(format!("fuzz.{ext}"));
    std::fs::write(&path, data).expect("write the input file");
    path
}
