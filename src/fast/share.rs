//! Vertices shared by triangles, found once per scene ([`super::Prepared`]) so that a frame
//! shades each Gouraud vertex once per setup chunk instead of once per triangle that uses it.
//!
//! A mesh stores its vertices per triangle ([`crate::scene::Triangle`]): on an icosphere each
//! vertex is repeated in six triangles (five for the twelve first ones), so shading the three
//! vertices of every Gouraud triangle drawn runs the lighting kernel up to six times per vertex
//! of the mesh. The kernel is lane-wise (no lane's
//! result depends on another lane), so equal inputs give equal bits wherever they are shaded:
//! a triangle vertex may take its colour from another one whose shading request is the same.
//!
//! The request of a triangle vertex is (camera-relative position, vertex normal, material), and
//! the position is `P - eye` narrowed to f32: equal world positions give equal requests in every
//! frame. So two triangle vertices share one vertex here when their world positions, vertex
//! normals and materials are the same bits. A vertex whose normal narrows to zero is shaded with
//! its triangle's face normal (`src/fast/render.rs`), so each such vertex is its own. Sharing is
//! within a setup chunk ([`super::render::CHUNK`] triangles), because a frame shades each chunk
//! in its own parallel task: a vertex on a chunk boundary is shaded once in each chunk.

use super::render::{CHUNK, f3};
use crate::scene::Triangle;
use glam::DVec3;
use rayon::prelude::*;
use std::collections::HashMap;

/// Per setup chunk, which of its triangle vertices share a vertex.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SharedVertices {
    /// Per triangle vertex (three per triangle, in the scene's order), the index of its vertex
    /// among its chunk's distinct vertices (numbered from 0 in each chunk, in order of first
    /// use). Empty: nothing shared (every frame shades each triangle's vertices on its own).
    pub ids: Vec<u32>,
    /// Per chunk, the number of its distinct vertices.
    pub counts: Vec<u32>,
}

impl SharedVertices {
    /// The shared vertices of `triangles`, chunk by chunk (in parallel).
    pub fn of(triangles: &[Triangle]) -> SharedVertices {
        let per_chunk: Vec<(Vec<u32>, u32)> = triangles.par_chunks(CHUNK).map(chunk_ids).collect();
        let mut ids = Vec::with_capacity(3 * triangles.len());
        let mut counts = Vec::with_capacity(per_chunk.len());
        for (c, n) in per_chunk {
            ids.extend_from_slice(&c);
            counts.push(n);
        }
        SharedVertices { ids, counts }
    }

    /// Chunk `c`'s ids (three per triangle) and its number of distinct vertices, or None when
    /// nothing is shared.
    pub fn chunk(&self, c: usize) -> Option<(&[u32], usize)> {
        let n = *self.counts.get(c)? as usize;
        let start = 3 * CHUNK * c;
        let end = (start + 3 * CHUNK).min(self.ids.len());
        Some((&self.ids[start..end], n))
    }
}

/// The world positions of [`SharedVertices`]' distinct vertices, chunk by chunk, and each
/// triangle's object: what a frame of a prepared scene reads instead of the scene's triangles
/// once their other fields are kept (`render::place`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VertexPositions {
    /// Per chunk, its distinct vertices' positions (in the order of their ids).
    pos: Vec<DVec3>,
    /// Where each chunk's positions start in `pos` (one entry per chunk, then the end).
    start: Vec<usize>,
    /// Per triangle, its object.
    objects: Vec<u32>,
}

/// One chunk's part of [`VertexPositions`], with its triangle vertices' ids.
#[derive(Clone, Copy)]
pub struct ChunkVertices<'a> {
    pub pos: &'a [DVec3],
    pub ids: &'a [u32],
    pub objects: &'a [u32],
}

impl VertexPositions {
    /// The positions of `shared`'s vertices in `triangles` (those it was found for). Empty
    /// when nothing is shared, or when an object index does not fit in 32 bits.
    pub fn of(triangles: &[Triangle], shared: &SharedVertices) -> VertexPositions {
        if shared.ids.len() != 3 * triangles.len()
            || triangles.iter().any(|t| t.object > u32::MAX as usize)
        {
            return VertexPositions::default();
        }
        let mut start = Vec::with_capacity(shared.counts.len() + 1);
        let mut at = 0;
        for &n in &shared.counts {
            start.push(at);
            at += n as usize;
        }
        start.push(at);
        let mut pos = vec![DVec3::ZERO; at];
        for (i, t) in triangles.iter().enumerate() {
            let base = start[i / CHUNK];
            for j in 0..3 {
                // Every vertex of one id has the same position bits (they are part of the key).
                pos[base + shared.ids[3 * i + j] as usize] = t.p[j];
            }
        }
        let objects = triangles.iter().map(|t| t.object as u32).collect();
        VertexPositions {
            pos,
            start,
            objects,
        }
    }

    /// Chunk `c`'s vertices, or None when there are none kept.
    pub fn chunk<'a>(&'a self, shared: &'a SharedVertices, c: usize) -> Option<ChunkVertices<'a>> {
        let (ids, _) = shared.chunk(c)?;
        let pos = &self.pos[*self.start.get(c)?..*self.start.get(c + 1)?];
        let objects = self.objects.get(c * CHUNK..c * CHUNK + ids.len() / 3)?;
        Some(ChunkVertices { pos, ids, objects })
    }
}

/// The request key of a triangle vertex: world position and vertex normal (f64 bits) and
/// material.
type Key = ([u64; 3], [u64; 3], usize);

fn chunk_ids(tris: &[Triangle]) -> (Vec<u32>, u32) {
    let mut seen: HashMap<Key, u32> = HashMap::with_capacity(tris.len());
    let mut ids = Vec::with_capacity(3 * tris.len());
    let mut next = 0u32;
    for t in tris {
        for j in 0..3 {
            let n = t.n[j];
            // The frame's test for "no vertex normal" (the f32 normal compared with zero).
            let zero = f3(n) == [0.0f32; 3];
            let id = if zero {
                None
            } else {
                let key = (
                    t.p[j].to_array().map(f64::to_bits),
                    n.to_array().map(f64::to_bits),
                    t.material,
                );
                Some(*seen.entry(key).or_insert(next))
            };
            match id {
                Some(i) if i != next => ids.push(i),
                _ => {
                    ids.push(next);
                    next += 1;
                }
            }
        }
    }
    (ids, next)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Shading;
    use glam::DVec3;

    fn tri(p: [DVec3; 3], n: [DVec3; 3], material: usize) -> Triangle {
        Triangle {
            p,
            n,
            material,
            object: 0,
            shading: Shading::Gouraud,
            normals_from_file: false,
        }
    }

    /// Each triangle vertex finds its own world position and its triangle's object in its
    /// chunk's part of the table, across chunk boundaries, and the table is smaller than the
    /// triangle vertices (a strip's vertex is in three triangles).
    #[test]
    fn vertex_positions_give_each_triangle_vertex_its_own_position() {
        let v = |k: usize| DVec3::new(k as f64 * 0.5, (k % 2) as f64, 0.25);
        let tris: Vec<Triangle> = (0..2 * CHUNK + 5)
            .map(|i| Triangle {
                object: i % 3,
                ..tri([v(i), v(i + 1), v(i + 2)], [DVec3::Z; 3], 0)
            })
            .collect();
        let shared = SharedVertices::of(&tris);
        let table = VertexPositions::of(&tris, &shared);
        assert!(
            3 * table.pos.len() < 2 * shared.ids.len(),
            "{}",
            table.pos.len()
        );
        for (i, t) in tris.iter().enumerate() {
            let (c, k) = (i / CHUNK, i % CHUNK);
            let ch = table.chunk(&shared, c).expect("a chunk's vertices");
            assert_eq!(ch.objects[k], t.object as u32);
            for j in 0..3 {
                assert_eq!(
                    ch.pos[ch.ids[3 * k + j] as usize],
                    t.p[j],
                    "triangle {i} vertex {j}"
                );
            }
        }
        assert!(table.chunk(&shared, 3).is_none());
        // Nothing shared, nothing kept.
        assert_eq!(
            VertexPositions::of(&tris, &SharedVertices::default()),
            VertexPositions::default()
        );
    }

    #[test]
    fn vertices_are_shared_only_when_position_normal_and_material_match() {
        let (a, b, c, d) = (DVec3::X, DVec3::Y, DVec3::Z, DVec3::ONE);
        let up = DVec3::Z;
        let tilted = DVec3::new(0.0, 0.6, 0.8);
        let tris = [
            // 0, 1, 2: new.
            tri([a, b, c], [up; 3], 0),
            // a and c again (0, 2), d new (3).
            tri([a, c, d], [up; 3], 0),
            // Same positions, another material: all new (4, 5, 6).
            tri([a, b, c], [up; 3], 1),
            // a with another normal: new (7); b as in the first triangle (1).
            tri([a, b, d], [tilted, up, up], 0),
            // Zero normals (and one that narrows to zero): each its own (8, 9, 10).
            tri(
                [a, b, c],
                [DVec3::ZERO, DVec3::ZERO, DVec3::splat(1e-300)],
                0,
            ),
            // -0.0 is another bit pattern from 0.0: a new vertex (11).
            tri([DVec3::new(-0.0, 1.0, 0.0), a, d], [up; 3], 0),
        ];
        let s = SharedVertices::of(&tris);
        assert_eq!(
            s.ids,
            [0, 1, 2, 0, 2, 3, 4, 5, 6, 7, 1, 3, 8, 9, 10, 11, 0, 3]
        );
        assert_eq!(s.counts, [12]);
        assert_eq!(s.chunk(0), Some((&s.ids[..], 12)));
        assert_eq!(s.chunk(1), None);
    }

    #[test]
    fn each_chunk_numbers_its_own_vertices() {
        let (a, b, c) = (DVec3::X, DVec3::Y, DVec3::Z);
        let tris = vec![tri([a, b, c], [DVec3::Z; 3], 0); CHUNK + 2];
        let s = SharedVertices::of(&tris);
        assert_eq!(s.counts, [3, 3]);
        assert_eq!(s.ids.len(), 3 * (CHUNK + 2));
        let (last, n) = s.chunk(1).unwrap();
        assert_eq!((last, n), (&[0, 1, 2, 0, 1, 2][..], 3));
        assert!(s.ids[..3 * CHUNK].chunks(3).all(|t| t == [0, 1, 2]));
    }
}
