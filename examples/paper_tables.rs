//! Reproduce Tables 1 and 2 of Hildebrandt & Polthier (2011), with the cotan and
//! Belkin–Sun–Wang operators alongside, plus the paper's remark on r = h^{1/2} with
//! centred hats, the symmetric variant, and irregular (jittered) tori.
//!
//! ```text
//! cargo run --release --example paper_tables            # default levels (about 1–3 min)
//! cargo run --release --example paper_tables -- --full  # finer levels
//! ```
//!
//! All tables use the paper's radius rule `r = h^α` (c = ℓ = 1), the lumped mass and the
//! torus R = 2, ρ = 1 sampled on a regular nu × nv = 2n × n grid with quads split along
//! alternating diagonals (`fair::scenes::torus`). Pointwise errors (Table 1) are computed on
//! local patches of the full mesh: every vertex within the hat's (or heat kernel's) support
//! has its complete one-ring in the patch, which the boundary rule checks, so the figures
//! equal those of the full mesh while the mesh can be refined far beyond what fits in
//! memory. h is always the mesh size of the full mesh.

use fair::energy::willmore::{willmore_energy, WillmoreOptions};
use fair::mesh::measures::circumradius;
use fair::operators::belkin::{BelkinOperator, HeatTime};
use fair::operators::laplacian::{stiffness_times, LaplacianKind, LaplacianOptions};
use fair::operators::radius::RadiusRule;
use fair::operators::{cotan_stiffness_with_boundary, lumped_mass, HatOperator};
use fair::scenes::{split_quad, torus, torus_mean_curvature, torus_point, TorusParams};
use fair::util::SplitMix64;
use fair::{TriMesh, Vec3};
use std::collections::HashMap;
use std::f64::consts::{PI, TAU};
use std::time::Instant;

const MAJOR: f64 = 2.0;
const MINOR: f64 = 1.0;

fn exact_torus_w() -> f64 {
    let c: f64 = MAJOR / MINOR;
    PI * PI * c * c / (c * c - 1.0).sqrt()
}

fn eoc(e0: f64, e1: f64, h0: f64, h1: f64) -> f64 {
    (e0 / e1).ln() / (h0 / h1).ln()
}

/// One column of a table: errors per level (None = not computed).
struct Column {
    name: String,
    errors: Vec<Option<f64>>,
}

impl Column {
    /// A column with no errors yet.
    fn new(name: impl Into<String>) -> Self {
        Column {
            name: name.into(),
            errors: Vec::new(),
        }
    }
}

fn fmt_opt(x: Option<f64>, prec: usize) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.prec$}"),
        _ => "—".into(),
    }
}

/// Print a markdown table: h, then (error, eoc) per column, then the paper's columns.
fn print_table(title: &str, h: &[f64], cols: &[Column], paper: &[(&str, &[f64], &[f64])]) {
    println!("\n### {title}\n");
    let mut head = String::from("| h |");
    let mut rule = String::from("|---|");
    for c in cols {
        head += &format!(" {} | eoc |", c.name);
        rule += "---|---|";
    }
    for (name, _, _) in paper {
        head += &format!(" paper h | paper {name} | eoc |");
        rule += "---|---|---|";
    }
    println!("{head}\n{rule}");
    let rows = h
        .len()
        .max(paper.iter().map(|p| p.1.len()).max().unwrap_or(0));
    for i in 0..rows {
        let mut line = format!(
            "| {} |",
            h.get(i).map(|x| format!("{x:.5}")).unwrap_or_default()
        );
        for c in cols {
            let e = c.errors.get(i).copied().flatten();
            let rate = if i > 0 {
                match (c.errors.get(i - 1).copied().flatten(), e) {
                    (Some(a), Some(b)) if a > 0.0 && b > 0.0 => Some(eoc(a, b, h[i - 1], h[i])),
                    _ => None,
                }
            } else {
                None
            };
            line += &format!(" {} | {} |", fmt_opt(e, 5), fmt_opt(rate, 2));
        }
        for (_, ph, pe) in paper {
            match (ph.get(i), pe.get(i)) {
                (Some(&hh), Some(&ee)) => {
                    let rate = if i > 0 {
                        Some(eoc(pe[i - 1], ee, ph[i - 1], hh))
                    } else {
                        None
                    };
                    line += &format!(" {hh:.7} | {ee:.7} | {} |", fmt_opt(rate, 2));
                }
                _ => line += " | | |",
            }
        }
        println!("{line}");
    }
}

// ---------------------------------------------------------------------------------------
// Torus grid: mesh size and local patches.

/// Mesh size of the full nu × nv torus grid: the circumradii repeat with period 2 in i
/// (the alternating split) and are the same for every u, so columns i = 0, 1 cover them.
fn torus_grid_h(nu: usize, nv: usize) -> f64 {
    let p = |i: usize, j: usize| {
        torus_point(
            MAJOR,
            MINOR,
            TAU * (i % nu) as f64 / nu as f64,
            TAU * (j % nv) as f64 / nv as f64,
        )
    };
    let mut h: f64 = 0.0;
    for i in 0..2 {
        for j in 0..nv {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            let tris = if (i + j) % 2 == 0 {
                [(a, b, c), (a, c, d)]
            } else {
                [(a, b, d), (b, c, d)]
            };
            for (x, y, z) in tris {
                h = h.max(circumradius(&x, &y, &z));
            }
        }
    }
    h
}

/// The part of `fair::scenes::torus(nu, nv)` (same positions, same faces) around grid
/// vertex (i0, j0) that holds every vertex within `radius` of it with its one-ring: the
/// grid cells within a parameter window sized conservatively for the radius. Returns the
/// patch and the index of (i0, j0) in it. Falls back to the full torus when the window
/// would cover most of it.
fn torus_patch(nu: usize, nv: usize, i0: usize, j0: usize, radius: f64) -> (TriMesh, usize) {
    let du = TAU / nu as f64;
    let dv = TAU / nv as f64;
    // Chord ≥ (2/π)·arc below a half turn; arcs along u are at least (R − ρ)·Δu.
    let di = ((radius * PI / 2.0) / ((MAJOR - MINOR) * du)).ceil() as usize + 3;
    let dj = ((radius * PI / 2.0) / (MINOR * dv)).ceil() as usize + 3;
    if 2 * di + 2 >= nu || 2 * dj + 2 >= nv {
        let mesh = torus(&TorusParams {
            major_radius: MAJOR,
            minor_radius: MINOR,
            nu,
            nv,
            jitter: 0.0,
            seed: 1,
        });
        return (mesh, i0 * nv + j0);
    }
    let mut index: HashMap<(usize, usize), usize> = HashMap::new();
    let mut positions = Vec::new();
    let mut id = |i: usize, j: usize, positions: &mut Vec<Vec3>| {
        let key = (i % nu, j % nv);
        *index.entry(key).or_insert_with(|| {
            positions.push(torus_point(
                MAJOR,
                MINOR,
                TAU * key.0 as f64 / nu as f64,
                TAU * key.1 as f64 / nv as f64,
            ));
            positions.len() - 1
        })
    };
    let mut faces = Vec::new();
    for ii in 0..2 * di {
        for jj in 0..2 * dj {
            // Global cell (i, j), wrapped.
            let i = (i0 + nu - di + ii) % nu;
            let j = (j0 + nv - dj + jj) % nv;
            let quad = [
                id(i, j, &mut positions),
                id(i + 1, j, &mut positions),
                id(i + 1, j + 1, &mut positions),
                id(i, j + 1, &mut positions),
            ];
            faces.extend(split_quad(quad, (i + j) % 2 == 0));
        }
    }
    let centre = id(i0, j0, &mut positions);
    (TriMesh::new(positions, faces), centre)
}

// ---------------------------------------------------------------------------------------
// Icosphere: mesh size and local patches.

fn icosahedron() -> (Vec<Vec3>, Vec<[usize; 3]>) {
    let m = fair::scenes::icosphere(0);
    (m.positions, m.faces)
}

/// Refine the icosahedron `level` times (midpoints projected to the unit sphere, exactly as
/// `fair::scenes::icosphere`), keeping at each level only the faces for which `keep(face
/// corners, level)` holds. Returns the mesh.
fn icosphere_where(level: u32, keep: impl Fn(&[Vec3; 3], u32) -> bool) -> TriMesh {
    let (mut positions, mut faces) = icosahedron();
    for l in 0..level {
        let mut midpoint: HashMap<(usize, usize), usize> = HashMap::new();
        let mut next = Vec::new();
        for &[a, b, c] in &faces {
            if !keep(&[positions[a], positions[b], positions[c]], l) {
                continue;
            }
            let mut mid = |x: usize, y: usize, positions: &mut Vec<Vec3>| {
                let key = (x.min(y), x.max(y));
                *midpoint.entry(key).or_insert_with(|| {
                    positions.push(((positions[x] + positions[y]) * 0.5).normalize());
                    positions.len() - 1
                })
            };
            let ab = mid(a, b, &mut positions);
            let bc = mid(b, c, &mut positions);
            let ca = mid(c, a, &mut positions);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    let mut mesh = TriMesh::new(positions, faces);
    mesh.compact_vertices();
    mesh
}

/// Mesh size of the full icosphere of `level`: all 20 base faces are congruent and their
/// refinements too, so one base face suffices.
fn icosphere_h(level: u32) -> f64 {
    let (p, f) = icosahedron();
    let base = [p[f[0][0]], p[f[0][1]], p[f[0][2]]];
    let mesh = icosphere_where(level, |t, l| l > 0 || *t == base);
    fair::mesh::measures::mesh_size(&mesh, fair::mesh::measures::MeshSize::Circumradius)
}

/// A generic vertex of the icosphere (no symmetry axis or mirror plane through it): the
/// level-3 vertex nearest to barycentric (5, 2, 1)/8 of base face 0. It is a vertex of
/// every finer level, at the same position.
fn generic_sphere_point() -> Vec3 {
    let (p, f) = icosahedron();
    let target = (p[f[0][0]] * 5.0 + p[f[0][1]] * 2.0 + p[f[0][2]]).normalize();
    let mesh = fair::scenes::icosphere(3);
    *mesh
        .positions
        .iter()
        .min_by(|a, b| (*a - target).norm().total_cmp(&(*b - target).norm()))
        .expect("vertices")
}

/// The vertex of `mesh` nearest to `p` (the first of equally near ones).
fn nearest_vertex(mesh: &TriMesh, p: &Vec3) -> usize {
    mesh.positions
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - p).norm().total_cmp(&(b.1 - p).norm()))
        .map(|(i, _)| i)
        .expect("vertices")
}

/// Radial noise of amplitude `a` keyed on the exact position, so a vertex gets the same
/// noise in every patch: `x ← x·(1 + a·u)`, u uniform in [−1, 1].
fn noisy(x: &Vec3, a: f64) -> Vec3 {
    let mut key = 0x9E37_79B9_7F4A_7C15u64;
    for c in x.iter() {
        key = key.rotate_left(21) ^ c.to_bits();
        key = key.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    }
    let u = SplitMix64::new(key).symmetric();
    x * (1.0 + a * u)
}

// ---------------------------------------------------------------------------------------
// Pointwise estimates at one point.

/// Mean curvature estimates at vertex `c` of `mesh` (which must hold the supports).
struct PointEstimates {
    mesh: TriMesh,
    sx: Vec<Vec3>,
    mass: Vec<f64>,
    boundary: Vec<bool>,
    referenced: Vec<bool>,
}

impl PointEstimates {
    fn new(mesh: TriMesh) -> Self {
        let (s, boundary) = cotan_stiffness_with_boundary(&mesh);
        let sx = stiffness_times(&s.matrix, &mesh.positions);
        let mass = lumped_mass(&mesh);
        let referenced = mesh.referenced_vertices();
        PointEstimates {
            mesh,
            sx,
            mass,
            boundary,
            referenced,
        }
    }

    /// `−⟨S X | φ_centre⟩` with the hat of radius r centred at `centre`.
    fn hat(&self, centre: &Vec3, r: f64) -> Vec3 {
        let hats = HatOperator::new(
            &self.mesh.positions,
            &self.mass,
            &self.boundary,
            &self.referenced,
            r,
        )
        .expect("hat operator");
        let s = hats.apply_at(centre, &self.sx);
        assert!(
            !s.touches_boundary,
            "patch too small for r = {r}: the hat reaches its boundary"
        );
        -s.value
    }

    fn cotan(&self, v: usize) -> Vec3 {
        assert!(!self.boundary[v]);
        -self.sx[v] / self.mass[v]
    }

    fn belkin(&self, v: usize, t: f64) -> Vec3 {
        let op = BelkinOperator::new(
            &self.mesh.positions,
            &self.mass,
            &self.boundary,
            &self.referenced,
            t,
        )
        .expect("belkin operator");
        let x = self.mesh.positions[v];
        let (value, touches) = op.apply_at(&x, &x, &self.mesh.positions);
        assert!(!touches, "patch too small for the heat kernel t = {t}");
        value
    }
}

fn heat_cut(t: f64) -> f64 {
    fair::operators::belkin::heat_cutoff(t)
}

/// The BSW heat parameter t = h^{2/5} (ℓ = 1) and the hat-matched t = 0.075 r².
fn bsw_t(h: f64) -> f64 {
    h.powf(0.4)
}

// ---------------------------------------------------------------------------------------

fn table1_torus(levels: &[usize], budget: usize) {
    let t0 = Instant::now();
    let mut hs = Vec::new();
    let names = [
        "hp r=h^(1/3)",
        "hp r=h^(1/2) shifted",
        "hp r=h^(1/2)",
        "cotan",
        "belkin t=0.075r²",
        "belkin t=h^(2/5)",
    ];
    let mut cols: Vec<Column> = names.iter().map(|&n| Column::new(n)).collect();
    // One random direction (seeded) for every level, so the shift's effect is comparable
    // across levels; its length is √h/20 at each.
    let mut rng = SplitMix64::new(20110101);
    let dir = loop {
        let d = Vec3::new(rng.symmetric(), rng.symmetric(), rng.symmetric());
        if d.norm() > 0.1 && d.norm() <= 1.0 {
            break d.normalize();
        }
    };
    for &nv in levels {
        let nu = 2 * nv;
        let h = torus_grid_h(nu, nv);
        hs.push(h);
        let (i0, j0) = (0, nv / 8);
        let r3 = h.powf(1.0 / 3.0);
        let r2 = h.sqrt();
        let t_match = 0.075 * r3 * r3;
        let t_bsw = bsw_t(h);
        let need = (r3 + 4.0 * h).max(heat_cut(t_match) + 4.0 * h);
        let (patch, c) = torus_patch(nu, nv, i0, j0, need);
        let x = patch.positions[c];
        let exact = torus_mean_curvature(MAJOR, MINOR, &x);
        let est = PointEstimates::new(patch);
        let err = |v: Vec3| Some((v - exact).norm());
        cols[0].errors.push(err(est.hat(&x, r3)));
        // Shift the centre by the random direction, length √h/20.
        cols[1]
            .errors
            .push(err(est.hat(&(x + dir * (h.sqrt() / 20.0)), r2)));
        cols[2].errors.push(err(est.hat(&x, r2)));
        cols[3].errors.push(err(est.cotan(c)));
        cols[4].errors.push(err(est.belkin(c, t_match)));
        // The BSW choice reaches far: only where the whole torus is small enough.
        if nu * nv <= budget {
            let full = PointEstimates::new(torus_patch(nu, nv, i0, j0, 1e9).0);
            cols[5].errors.push(err(full.belkin(i0 * nv + j0, t_bsw)));
        } else {
            cols[5].errors.push(None);
        }
    }
    let paper_h = [
        0.9907594, 0.4072441, 0.1376594, 0.0407502, 0.0111478, 0.0042305, 0.0015209,
    ];
    let paper_3 = [
        0.1473438, 0.0718663, 0.0343882, 0.0151471, 0.0063759, 0.0033417, 0.0016897,
    ];
    let paper_2 = [
        0.1655998, 0.0816863, 0.0439559, 0.0238574, 0.0126259, 0.0078440, 0.0047346,
    ];
    print_table(
        "Table 1 (upper): torus R=2, ρ=1, |𝐇(x) − 𝐇_h(x)| at the vertex x = (u, v) = (0, π/4)",
        &hs,
        &cols,
        &[
            ("r=h^(1/3)", &paper_h, &paper_3),
            ("r=h^(1/2) shifted", &paper_h, &paper_2),
        ],
    );
    println!(
        "\ngrids nu × nv = 2n × n with n = {levels:?}; shifted: hat centre moved by √h/20 along a random direction (seeded, the same at every level); ({:.1} s)",
        t0.elapsed().as_secs_f64()
    );
}

fn table1_sphere(levels: &[u32], budget: usize) {
    let t0 = Instant::now();
    let names = [
        "hp r=h^(1/3)",
        "hp r=h",
        "hp r=h^(1/2)",
        "cotan",
        "belkin t=0.075r²",
        "belkin t=h^(2/5)",
    ];
    let mut cols: Vec<Column> = names.iter().map(|&n| Column::new(n)).collect();
    let mut hs = Vec::new();
    let p0 = generic_sphere_point();
    for &level in levels {
        let h = icosphere_h(level);
        hs.push(h);
        let r3 = h.powf(1.0 / 3.0);
        let t_match = 0.075 * r3 * r3;
        let t_bsw = bsw_t(h);
        let build = |reach: f64| {
            let reach = reach + 6.0 * h + 2.0 * h * h;
            // A face at level l has diameter below 1.3·2^{−l}.
            let mut patch = icosphere_where(level, |t, l| {
                let diam = 1.3 * 0.5f64.powi(l as i32);
                t.iter().any(|x| (x - p0).norm() <= reach + diam)
            });
            for x in &mut patch.positions {
                *x = noisy(x, h * h);
            }
            patch
        };
        let patch = build(r3.max(heat_cut(t_match)));
        let c = nearest_vertex(&patch, &p0);
        let y = patch.positions[c];
        let exact = -2.0 * y.normalize();
        let est = PointEstimates::new(patch);
        let err = |v: Vec3| Some((v - exact).norm());
        cols[0].errors.push(err(est.hat(&y, r3)));
        cols[1].errors.push(err(est.hat(&y, h)));
        cols[2].errors.push(err(est.hat(&y, h.sqrt())));
        cols[3].errors.push(err(est.cotan(c)));
        cols[4].errors.push(err(est.belkin(c, t_match)));
        let full_n = 10 * 4usize.pow(level) + 2;
        if full_n <= budget {
            let full = build(10.0);
            let cf = nearest_vertex(&full, &p0);
            let fe = PointEstimates::new(full);
            cols[5].errors.push(err(fe.belkin(cf, t_bsw)));
        } else {
            cols[5].errors.push(None);
        }
    }
    let paper_h = [
        0.1819730, 0.0615573, 0.0182239, 0.0049855, 0.0018919, 0.0006802,
    ];
    let paper_3 = [
        0.1159240, 0.0469350, 0.0206826, 0.0087871, 0.0045958, 0.0023197,
    ];
    let paper_1 = [
        0.0681956, 0.6798970, 0.0328904, 0.5920200, 0.1372740, 0.0918593,
    ];
    print_table(
        "Table 1 (lower): unit icosphere with radial vertex noise ±h², |𝐇(x) − 𝐇_h(x)| at a generic vertex",
        &hs,
        &cols,
        &[("r=h^(1/3)", &paper_h, &paper_3), ("r=h", &paper_h, &paper_1)],
    );
    println!(
        "\nicosphere levels {levels:?}; noise x ← x·(1 + h²·u), u uniform in [−1, 1]; ({:.1} s)",
        t0.elapsed().as_secs_f64()
    );
}

fn torus_w(nv: usize, jitter: f64, opts: &WillmoreOptions) -> (f64, f64, f64) {
    let mesh = torus(&TorusParams {
        major_radius: MAJOR,
        minor_radius: MINOR,
        nu: 2 * nv,
        nv,
        jitter,
        seed: 7 + nv as u64,
    });
    let w = willmore_energy(&mesh, opts).expect("energy");
    // Largest pointwise error over the vertices.
    let max_err = w
        .curvature
        .vectors
        .iter()
        .zip(&mesh.positions)
        .map(|(hv, x)| (hv - torus_mean_curvature(MAJOR, MINOR, x)).norm())
        .fold(0.0, f64::max);
    (w.curvature.mesh_size_h, w.energy, max_err)
}

fn opts(kind: LaplacianKind, alpha: f64, heat: HeatTime) -> WillmoreOptions {
    WillmoreOptions {
        laplacian: LaplacianOptions {
            kind,
            radius: RadiusRule::paper(alpha),
            heat,
        },
        ..Default::default()
    }
}

fn table2(levels: &[usize], budget_pairs: f64, jitter: f64) {
    let t0 = Instant::now();
    let exact = exact_torus_w();
    let settings: Vec<(&str, WillmoreOptions, f64)> = vec![
        (
            "hp r=h^(1/3)",
            opts(LaplacianKind::Hp, 1.0 / 3.0, HeatTime::MatchHat),
            1.0,
        ),
        (
            "hp-sym r=h^(1/3)",
            opts(LaplacianKind::HpSym, 1.0 / 3.0, HeatTime::MatchHat),
            1.0,
        ),
        (
            "hp r=h^(1/2)",
            opts(LaplacianKind::Hp, 0.5, HeatTime::MatchHat),
            1.0,
        ),
        (
            "hp-sym r=h^(1/2)",
            opts(LaplacianKind::HpSym, 0.5, HeatTime::MatchHat),
            1.0,
        ),
        (
            "cotan",
            opts(LaplacianKind::Cotan, 1.0 / 3.0, HeatTime::MatchHat),
            0.0,
        ),
        (
            "belkin t=0.075r²",
            opts(LaplacianKind::Belkin, 1.0 / 3.0, HeatTime::MatchHat),
            24.0,
        ),
        (
            "belkin t=h^(2/5)",
            opts(
                LaplacianKind::Belkin,
                1.0 / 3.0,
                HeatTime::Scaled {
                    exponent: 0.4,
                    scale: 1.0,
                    reference_length: fair::operators::ReferenceLength::Fixed(1.0),
                },
            ),
            -1.0,
        ),
    ];
    let mut w_cols: Vec<Column> = settings
        .iter()
        .map(|(n, _, _)| Column::new(format!("W−W_h {n}")))
        .collect();
    let mut p_cols: Vec<Column> = settings
        .iter()
        .map(|(n, _, _)| Column::new(format!("max |𝐇−𝐇_h| {n}")))
        .collect();
    let mut hs = Vec::new();
    let mut values = Vec::new();
    for &nv in levels {
        let n = 2 * nv * nv;
        let mut h_level = 0.0;
        let mut row = Vec::new();
        for (k, (_, o, cost)) in settings.iter().enumerate() {
            // Rough pair count: n × neighbours (the torus area 4π²Rρ ≈ 79); cost 0 marks the
            // one-ring operator, a negative cost the all-pairs heat kernel.
            let hh = torus_grid_h(2 * nv, nv);
            let support = match k {
                2 | 3 => hh.sqrt(),
                _ => hh.powf(1.0 / 3.0),
            };
            let pairs = if *cost < 0.0 {
                (n as f64) * (n as f64)
            } else if *cost == 0.0 {
                7.0 * n as f64
            } else {
                n as f64 * (n as f64 / 79.0) * PI * support * support * cost.max(1.0)
            };
            if pairs > budget_pairs {
                w_cols[k].errors.push(None);
                p_cols[k].errors.push(None);
                row.push(None);
                continue;
            }
            let (h, w, maxe) = torus_w(nv, jitter, o);
            h_level = h;
            w_cols[k].errors.push(Some(exact - w));
            p_cols[k].errors.push(Some(maxe));
            row.push(Some(w));
        }
        hs.push(h_level);
        values.push(row);
    }
    let paper_h = [
        0.6181260, 0.3542860, 0.1909680, 0.0973871, 0.0491797, 0.0247127, 0.0123872, 0.0062014,
    ];
    let paper_e = [
        2.931210, 1.799680, 1.058190, 0.594268, 0.332392, 0.186275, 0.105310, 0.060178,
    ];
    let label = if jitter > 0.0 {
        format!(
            "Irregular tori (parameter grid jittered by ±{:.2} steps): W − W_h, W = {exact:.6}",
            jitter / 2.0
        )
    } else {
        format!(
            "Table 2: Willmore energy of the torus R=2, ρ=1, W − W_h (W = π²·4/√3 = {exact:.6})"
        )
    };
    // Signed errors: eoc from |error|.
    let abs_cols: Vec<Column> = w_cols
        .iter()
        .map(|c| Column {
            name: c.name.clone(),
            errors: c.errors.iter().map(|e| e.map(f64::abs)).collect(),
        })
        .collect();
    let paper: [(&str, &[f64], &[f64]); 1] = [("W−W_h", &paper_h, &paper_e)];
    print_table(
        &label,
        &hs,
        &abs_cols[..1],
        &paper[..(jitter == 0.0) as usize],
    );
    print_table(
        &format!("{label} — all operators (|W − W_h|)"),
        &hs,
        &abs_cols,
        &[],
    );
    println!("\nsigned W − W_h (negative: W_h above W):");
    for (i, nv) in levels.iter().enumerate() {
        let cells: Vec<String> = w_cols.iter().map(|c| fmt_opt(c.errors[i], 4)).collect();
        println!("  {}×{nv}: {}", 2 * nv, cells.join(" | "));
    }
    if jitter == 0.0 {
        if let Some(i) = levels.iter().position(|&nv| nv == 128) {
            if let Some(Some(w)) = values[i].first() {
                println!(
                    "\ncross-check 256×128, hp r=h^(1/3), c=ℓ=1, lumped: W_h = {w:.6} (independent implementation: 22.256174)"
                );
            }
        }
    }
    print_table(
        &format!(
            "{} — largest pointwise error over all vertices",
            if jitter > 0.0 {
                "Irregular tori"
            } else {
                "Regular tori"
            }
        ),
        &hs,
        &p_cols,
        &[],
    );
    println!(
        "\ngrids 2n × n, n = {levels:?}; ({:.1} s)",
        t0.elapsed().as_secs_f64()
    );
}

fn main() {
    let full = std::env::args().any(|a| a == "--full");
    let t0 = Instant::now();
    println!("# Hildebrandt & Polthier (2011), Tables 1 and 2, reproduced by `fair`");
    println!(
        "\nradius r = h^α (c = ℓ = 1), lumped mass; eoc = log(e_i/e_{{i+1}}) / log(h_i/h_{{i+1}})."
    );
    let (torus_levels, sphere_levels, w_levels, budget): (Vec<usize>, Vec<u32>, Vec<usize>, usize) =
        if full {
            (
                (3..=13).map(|k| 1usize << k).collect(),
                (2..=11).collect(),
                (3..=11).map(|k| 1usize << k).collect(),
                200_000,
            )
        } else {
            (
                (3..=12).map(|k| 1usize << k).collect(),
                (2..=10).collect(),
                (3..=9).map(|k| 1usize << k).collect(),
                40_000,
            )
        };
    table1_torus(&torus_levels, budget);
    table1_sphere(&sphere_levels, budget);
    let pair_budget = if full { 4e10 } else { 4e9 };
    table2(&w_levels, pair_budget, 0.0);
    let jit_levels: Vec<usize> = w_levels
        .iter()
        .copied()
        .filter(|&n| n <= if full { 512 } else { 256 })
        .collect();
    table2(&jit_levels, pair_budget, 0.4);
    println!("\ntotal {:.1} s", t0.elapsed().as_secs_f64());
}
