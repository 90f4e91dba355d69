//! The storage stage's triangle index without gl_PrimitiveID. The fragment stage of
//! `--stage storage` fetches its triangle's record by index; reading gl_PrimitiveID for it
//! costs llvmpipe a pass of its own that writes the ID into every primitive's vertex data
//! (libc realloc and memmove, about an eighth of a bunny frame at K = 1; BENCHMARKS.md has
//! the before/after). Instead every
//! triangle is drawn with a first vertex that no other triangle starts with, and that vertex
//! carries the triangle's index: a flat attribute takes the first (provoking) vertex's value,
//! so the fragment stage reads its index as a plain varying.
//!
//! Each triangle's vertices are rotated (the winding is kept) to start at a vertex not yet
//! taken; where all three are taken, its first vertex is copied. A closed mesh has about half
//! as many vertices as triangles, so the stream has about one vertex per triangle.

/// The storage stage's vertex stream for one mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProvokingStream {
    /// For each vertex of the stream, the mesh vertex it copies.
    pub source: Vec<u32>,
    /// For each vertex, the triangle that starts with it (`NONE`: none does).
    pub triangle: Vec<u32>,
    /// The triangles, in the mesh's order, over the stream's vertices.
    pub indices: Vec<[u32; 3]>,
}

/// A vertex that starts no triangle.
pub const NONE: u32 = u32::MAX;

/// The stream for a mesh of `vertex_count` vertices and these triangles (indices below
/// `vertex_count`).
pub fn provoking_stream(vertex_count: usize, triangles: &[[u32; 3]]) -> ProvokingStream {
    let mut source: Vec<u32> = (0..vertex_count as u32).collect();
    let mut triangle = vec![NONE; vertex_count];
    let mut indices = Vec::with_capacity(triangles.len());
    for (t, tri) in triangles.iter().enumerate() {
        let t = t as u32;
        let free = (0..3).find(|&r| triangle[tri[r] as usize] == NONE);
        let rotated = match free {
            Some(r) => [tri[r], tri[(r + 1) % 3], tri[(r + 2) % 3]],
            None => {
                source.push(tri[0]);
                triangle.push(NONE);
                [(source.len() - 1) as u32, tri[1], tri[2]]
            }
        };
        triangle[rotated[0] as usize] = t;
        indices.push(rotated);
    }
    ProvokingStream {
        source,
        triangle,
        indices,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle starts with a vertex that carries its index and copies one of its own
    /// corners, with the winding kept.
    fn check(vertex_count: usize, triangles: &[[u32; 3]]) -> ProvokingStream {
        let s = provoking_stream(vertex_count, triangles);
        assert_eq!(s.source.len(), s.triangle.len());
        assert_eq!(s.indices.len(), triangles.len());
        for (t, (tri, out)) in triangles.iter().zip(&s.indices).enumerate() {
            assert_eq!(s.triangle[out[0] as usize], t as u32, "triangle {t}");
            let corners = out.map(|v| s.source[v as usize]);
            let r = (0..3).find(|&r| tri[r] == corners[0]).expect("a corner");
            assert_eq!(
                corners,
                [tri[r], tri[(r + 1) % 3], tri[(r + 2) % 3]],
                "triangle {t}: a rotation of its corners"
            );
        }
        s
    }

    #[test]
    fn every_triangle_gets_its_own_first_vertex() {
        // A fan of 6 triangles around vertex 0 (7 vertices): each finds a free corner.
        let fan: Vec<[u32; 3]> = (0..6).map(|i| [0, 1 + i, 1 + (i + 1) % 6]).collect();
        let s = check(7, &fan);
        assert_eq!(s.source.len(), 7, "no copies needed");
        // A closed octahedron: 8 triangles on 6 vertices, so at least 2 copies.
        let oct = [
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        let s = check(6, &oct);
        assert!(s.source.len() >= 8 && s.source.len() <= 6 + 8);
        // The same triangle twice (a degenerate mesh) and an empty one.
        check(3, &[[0, 1, 2], [0, 1, 2], [0, 1, 2], [0, 1, 2]]);
        assert_eq!(check(0, &[]), ProvokingStream::default());
    }
}
