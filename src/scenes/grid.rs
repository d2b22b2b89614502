/// The two triangles of the quad with corners `[a, b, c, d]` (in order around it), split
/// along the diagonal a–c when `along_ac`, else along b–d. Both keep the quad's orientation.
pub fn split_quad([a, b, c, d]: [usize; 4], along_ac: bool) -> [[usize; 3]; 2] {
    if along_ac {
        [[a, b, c], [a, c, d]]
    } else {
        [[a, b, d], [b, c, d]]
    }
}

/// Faces of an `ni × nj` grid of quads split along alternating diagonals: cell (i, j), with
/// the corner vertices `corners(i, j)` in order around it, is split by [`split_quad`] along
/// a–c where i + j is even and along b–d where it is odd. Cells come with i outer, j inner,
/// two triangles each; wrapping (a closed grid) is up to `corners`.
pub fn grid_faces(
    ni: usize,
    nj: usize,
    mut corners: impl FnMut(usize, usize) -> [usize; 4],
) -> Vec<[usize; 3]> {
    let mut faces = Vec::with_capacity(2 * ni * nj);
    for i in 0..ni {
        for j in 0..nj {
            faces.extend(split_quad(corners(i, j), (i + j) % 2 == 0));
        }
    }
    faces
}
