//! The software renderer (`fair::render`) and `fair render` / `--snapshot`, checked by pixel
//! statistics (coverage against the geometry's projected area, colour means), not hashes.

use fair::render::{render, Colors, Image, Panel, RenderOptions, View, BACKGROUND, HIGHLIGHT};
use fair::scenes::{icosphere, torus, TorusParams};
use fair::TriMesh;
use std::f64::consts::PI;
use std::path::Path;

#[path = "support/cli.rs"]
mod cli;
use cli::{fair, ok, s, scene};

fn read_png(path: &Path) -> Image {
    let file = std::io::BufReader::new(std::fs::File::open(path).expect("the PNG exists"));
    let mut reader = png::Decoder::new(file).read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).expect("one frame");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let pixels = buf[..info.buffer_size()]
        .chunks(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    Image {
        width: info.width as usize,
        height: info.height as usize,
        pixels,
    }
}

/// Pixels of `image` in columns `x0..x1` that are not background.
fn covered(image: &Image, x0: usize, x1: usize) -> Vec<[u8; 3]> {
    (0..image.height)
        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
        .map(|(x, y)| image.get(x, y))
        .filter(|&p| p != BACKGROUND)
        .collect()
}

fn mean(pixels: &[[u8; 3]]) -> [f64; 3] {
    let n = pixels.len().max(1) as f64;
    let mut m = [0.0; 3];
    for p in pixels {
        for k in 0..3 {
            m[k] += p[k] as f64 / n;
        }
    }
    m
}

fn options(w: usize, h: usize, view: &str) -> RenderOptions {
    RenderOptions {
        view: view.parse().unwrap(),
        ..RenderOptions::new(w, h)
    }
}

fn torus_mesh() -> TriMesh {
    torus(&TorusParams {
        major_radius: 2.0,
        minor_radius: 1.0,
        nu: 96,
        nv: 48,
        jitter: 0.0,
        seed: 1,
    })
}

#[test]
fn a_sphere_covers_its_projected_disc() {
    // The camera frames the bounding sphere at 0.94 of the half side: a disc of radius
    // 0.47·200 px, π·0.47² = 0.694 of the picture (less the polygon's small shortfall).
    let mesh = icosphere(4);
    for view in ["front", "top", "iso", "-120,-35"] {
        let image = render(
            &[Panel::new(&mesh, Colors::default())],
            &options(200, 200, view),
        )
        .unwrap();
        let c = image.coverage(BACKGROUND);
        assert!((c - PI * 0.47 * 0.47).abs() < 0.015, "{view}: coverage {c}");
        assert!(
            image.pixels.iter().all(|p| p[0] <= p[2]),
            "blue-grey surface, white background"
        );
    }
}

#[test]
fn views_show_the_torus_hole_from_the_axis_only() {
    let mesh = torus_mesh();
    let panel = [Panel::new(&mesh, Colors::default())];
    // Along the axis (+z is `front`): an annulus between radii 1 and 3 of a framed 3.
    let front = render(&panel, &options(300, 300, "front")).unwrap();
    let annulus = PI * (9.0 - 1.0) / 9.0 * 0.47 * 0.47;
    let c = front.coverage(BACKGROUND);
    assert!(
        (c - annulus).abs() < 0.015,
        "front coverage {c}, annulus {annulus}"
    );
    assert_eq!(front.get(150, 150), BACKGROUND, "the hole is empty");
    // From the side: a 6 × 2 rectangle with round ends, the centre covered.
    let side = render(&panel, &options(300, 300, "right")).unwrap();
    assert_ne!(side.get(150, 150), BACKGROUND);
    let c = side.coverage(BACKGROUND);
    let capsule = (4.0 * 2.0 + PI) / (6.0 * 6.0) * (0.94f64).powi(2);
    assert!(
        (c - capsule).abs() < 0.02,
        "side coverage {c}, expected {capsule}"
    );
}

#[test]
fn rendering_is_deterministic_and_sized() {
    let mesh = torus_mesh();
    let panel = [Panel::new(&mesh, Colors::default())];
    let opts = RenderOptions {
        wireframe: true,
        ..options(123, 77, "30,20")
    };
    let a = render(&panel, &opts).unwrap();
    let b = render(&panel, &opts).unwrap();
    assert_eq!((a.width, a.height), (123, 77));
    assert!(a == b, "the same input gives the same pixels");
}

#[test]
fn wireframe_darkens_without_changing_coverage() {
    let mesh = icosphere(3);
    let panel = [Panel::new(&mesh, Colors::default())];
    let plain = render(&panel, &options(240, 240, "iso")).unwrap();
    let wire = render(
        &panel,
        &RenderOptions {
            wireframe: true,
            ..options(240, 240, "iso")
        },
    )
    .unwrap();
    let (cp, cw) = (plain.coverage(BACKGROUND), wire.coverage(BACKGROUND));
    assert!((cp - cw).abs() < 0.002, "{cp} vs {cw}");
    let (mp, mw) = (
        mean(&covered(&plain, 0, 240)),
        mean(&covered(&wire, 0, 240)),
    );
    assert!(mw[0] < mp[0] - 15.0, "wireframe mean {mw:?}, plain {mp:?}");
}

#[test]
fn panels_share_one_camera() {
    let small = icosphere(3);
    let mut big = small.clone();
    for p in &mut big.positions {
        *p *= 2.0;
    }
    let image = render(
        &[
            Panel::new(&small, Colors::default()),
            Panel::new(&big, Colors::default()),
        ],
        &options(400, 200, "front"),
    )
    .unwrap();
    let (left, right) = (
        covered(&image, 0, 200).len(),
        covered(&image, 200, 400).len(),
    );
    // Same camera: the sphere of twice the radius covers four times the pixels.
    let ratio = right as f64 / left as f64;
    assert!((ratio - 4.0).abs() < 0.15, "ratio {ratio}");
}

#[test]
fn colours_and_colour_bar() {
    let mesh = icosphere(3);
    let red = vec![[200, 20, 20]; mesh.num_vertices()];
    let opts = RenderOptions {
        color_bar: Some(fair::render::ColorBar {
            clip: 0.5,
            label: "H".into(),
        }),
        ..options(300, 200, "front")
    };
    let image = render(&[Panel::new(&mesh, Colors::PerVertex(red))], &opts).unwrap();
    let bar_x = 210; // the sphere ends near 205, the bar strip starts at 222
    let m = mean(&covered(&image, 0, bar_x));
    assert!(m[0] > 3.0 * m[2], "a red sphere: {m:?}");
    let bar = covered(&image, bar_x, 300);
    assert!(
        bar.iter().any(|p| p[2] > 150 && p[0] < 80),
        "the bar has its blue end"
    );
    assert!(
        bar.iter().any(|p| p[0] > 150 && p[2] < 60),
        "and its red end"
    );
    let bad = render(
        &[Panel::new(&mesh, Colors::PerFace(vec![[0; 3]; 3]))],
        &opts,
    );
    assert!(bad.is_err(), "colours must match the mesh");
}

#[test]
fn bad_sizes_views_and_empty_meshes_are_refused() {
    let mesh = icosphere(1);
    assert!(render(
        &[Panel::new(&mesh, Colors::default())],
        &RenderOptions::new(0, 10)
    )
    .is_err());
    assert!(render(&[], &RenderOptions::new(10, 10)).is_err());
    assert!(render(
        &[Panel::new(&TriMesh::default(), Colors::default())],
        &RenderOptions::new(10, 10)
    )
    .is_err());
    for bad in ["sideways", "10", "1,2,3", "0,91", "nan,0"] {
        assert!(bad.parse::<View>().is_err(), "{bad}");
    }
    assert_eq!("back".parse::<View>().unwrap(), View::new(180.0, 0.0));
}

/// A sphere with holes and its filled version, through the binary.
fn holes_and_filled(dir: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let holes = scene(
        dir,
        "holes.obj",
        "sphere-holes",
        &["--level", "3", "--holes", "3"],
    );
    let filled = dir.join("filled.obj");
    ok(&fair(&[s(&holes), "-o", s(&filled), "--fill-holes", "-q"]));
    (holes, filled)
}

fn orange(pixels: &[[u8; 3]]) -> usize {
    // Lit or shaded, the highlight keeps red > green > blue with a wide red–blue gap.
    pixels
        .iter()
        .filter(|p| p[0] as i32 - p[2] as i32 > 60 && p[1] > p[2])
        .count()
}

#[test]
fn cli_highlights_the_filled_patches() {
    let dir = tempfile::tempdir().unwrap();
    let (holes, filled) = holes_and_filled(dir.path());
    let png = dir.path().join("h.png");
    ok(&fair(&[
        "render",
        s(&holes),
        "--compare",
        s(&filled),
        "--highlight-new",
        "--original",
        s(&holes),
        "-o",
        s(&png),
        "--size",
        "400x200",
        "--view",
        "iso",
        "-q",
    ]));
    let image = read_png(&png);
    assert_eq!(
        orange(&covered(&image, 0, 200)),
        0,
        "the original has no new faces"
    );
    assert!(
        orange(&covered(&image, 200, 400)) > 200,
        "the patches are highlighted"
    );
    let _ = HIGHLIGHT;
    // A mesh that does not start with the original's vertices is refused, nothing written.
    let other = scene(dir.path(), "ico.obj", "icosphere", &["--level", "2"]);
    let png2 = dir.path().join("refused.png");
    let out = fair(&[
        "render",
        s(&other),
        "--highlight-new",
        "--original",
        s(&holes),
        "-o",
        s(&png2),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!png2.exists());
}

#[test]
fn cli_curvature_and_displacement_colours() {
    let dir = tempfile::tempdir().unwrap();
    let ico = scene(dir.path(), "ico.obj", "icosphere", &["--level", "3"]);
    let big = dir.path().join("big.obj");
    // H > 0 everywhere on an outward sphere: red, never blue.
    let png = dir.path().join("h.png");
    ok(&fair(&[
        "render",
        s(&ico),
        "--color-by",
        "curvature",
        "-o",
        s(&png),
        "--size",
        "300x200",
        "-q",
    ]));
    let m = mean(&covered(&read_png(&png), 0, 200));
    assert!(m[0] > m[2] + 40.0, "curvature mean colour {m:?}");
    // Displacement against itself is 0 (neutral grey); against a shrunk copy outward (red).
    let mesh = fair::io::read_mesh(&ico).unwrap().mesh;
    let shrunk = TriMesh::new(
        mesh.positions.iter().map(|p| p * 0.9).collect(),
        mesh.faces.clone(),
    );
    fair::io::write_mesh(&big, &shrunk).unwrap();
    let displacement_mean = |reference: &Path, name: &str| {
        let png = dir.path().join(name);
        ok(&fair(&[
            "render",
            s(&ico),
            "--color-by",
            "displacement",
            "--reference",
            s(reference),
            "-o",
            s(&png),
            "-q",
        ]));
        mean(&covered(&read_png(&png), 0, 700))
    };
    let m0 = displacement_mean(&ico, "zero.png");
    assert!(
        (m0[0] - m0[2]).abs() < 10.0,
        "no displacement, no hue: {m0:?}"
    );
    let out = dir.path().join("out.png");
    let m1 = displacement_mean(&big, "out.png");
    assert!(m1[0] > m1[2] + 60.0, "outward displacement is red: {m1:?}");
    // Different vertex counts: the signed distance to the reference surface, outward
    // from a smaller, coarser sphere: red as well.
    let coarse = scene(dir.path(), "coarse.obj", "icosphere", &["--level", "1"]);
    let coarse_mesh = fair::io::read_mesh(&coarse).unwrap().mesh;
    let small = TriMesh::new(
        coarse_mesh.positions.iter().map(|p| p * 0.9).collect(),
        coarse_mesh.faces.clone(),
    );
    fair::io::write_mesh(&coarse, &small).unwrap();
    let m2 = displacement_mean(&coarse, "surface.png");
    assert!(
        m2[0] > m2[2] + 60.0,
        "outside the smaller surface is red: {m2:?}"
    );
    let bad = fair(&[
        "render",
        s(&ico),
        "--color-by",
        "displacement",
        "-o",
        s(&out),
    ]);
    assert_eq!(bad.status.code(), Some(2), "displacement needs --reference");
}

#[test]
fn cli_refuses_bad_options() {
    let dir = tempfile::tempdir().unwrap();
    let ico = scene(dir.path(), "ico.obj", "icosphere", &["--level", "1"]);
    for args in [
        vec!["--size", "0x10"],
        vec!["--size", "big"],
        vec!["--view", "sideways"],
        vec!["--color-by", "rainbow"],
        vec!["--reference", s(&ico)],
        vec!["--original", s(&ico)],
        vec![
            "--highlight-new",
            "--original",
            s(&ico),
            "--color-by",
            "curvature",
        ],
    ] {
        let png = dir.path().join("x.png");
        let mut all = vec!["render", s(&ico), "-o", s(&png)];
        all.extend(args.iter().copied());
        let out = fair(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(!png.exists());
    }
    let out = fair(&["render", s(&ico), "-o", s(&dir.path().join("x.jpg"))]);
    assert_eq!(out.status.code(), Some(2), "only PNG is written");
}

#[test]
fn snapshots_of_fairing_and_hole_filling() {
    let dir = tempfile::tempdir().unwrap();
    let noisy = scene(
        dir.path(),
        "noisy.obj",
        "icosphere",
        &["--level", "3", "--noise", "0.02"],
    );
    let (faired, snap) = (dir.path().join("faired.obj"), dir.path().join("fair.png"));
    // The Willmore flow (the noisy sphere's own minimiser is the sphere), so the
    // smoothing is strong enough to see in the picture.
    ok(&fair(&[
        s(&noisy),
        "-o",
        s(&faired),
        "--smoothing-length",
        "1.5",
        "--snapshot",
        s(&snap),
        "-q",
    ]));
    let image = read_png(&snap);
    assert_eq!((image.width, image.height), (1200, 600));
    let (l, r) = (covered(&image, 0, 600), covered(&image, 600, 1200));
    let ratio = r.len() as f64 / l.len() as f64;
    assert!(
        l.len() > 100_000 && (ratio - 1.0).abs() < 0.05,
        "{} / {}",
        l.len(),
        r.len()
    );
    // Noise makes neighbouring facets differ in brightness; faired, they vary less.
    let roughness = |img: &Image, x0: usize| {
        let mut sum = 0.0;
        let mut n = 0.0;
        for y in 150..450 {
            for x in x0 + 150..x0 + 450 {
                let (a, b) = (img.get(x, y), img.get(x + 1, y));
                if a != BACKGROUND && b != BACKGROUND {
                    sum += (a[0] as f64 - b[0] as f64).abs();
                    n += 1.0;
                }
            }
        }
        sum / n
    };
    let (before, after) = (roughness(&image, 0), roughness(&image, 600));
    assert!(after < 0.6 * before, "roughness {before} -> {after}");

    let (holes, _) = holes_and_filled(dir.path());
    let (filled, snap) = (dir.path().join("f2.obj"), dir.path().join("fill.png"));
    ok(&fair(&[
        s(&holes),
        "-o",
        s(&filled),
        "--fill-holes",
        "--snapshot",
        s(&snap),
        "-q",
    ]));
    let image = read_png(&snap);
    assert_eq!(orange(&covered(&image, 0, 600)), 0);
    assert!(orange(&covered(&image, 600, 1200)) > 1000);
    let bad = fair(&[
        s(&holes),
        "-o",
        s(&filled),
        "--fill-holes",
        "--snapshot",
        "x.svg",
        "--overwrite",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    let bad = fair(&[
        s(&noisy),
        "-o",
        s(&faired),
        "--snapshot",
        "x.svg",
        "--overwrite",
    ]);
    assert_eq!(bad.status.code(), Some(2));
}
