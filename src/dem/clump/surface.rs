//! The surfaces of the solids clumps stand for: what a picture of a stone
//! draws, kept with the world (and its checkpoints) so that any saved state
//! can be shown as stones rather than as the spheres that model them. The
//! dynamics never read them.

use std::sync::Arc;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::solid::{MassProperties, Solid};

/// Marks a clump with no surface (one given as spheres): drawn as its members.
pub const NO_SURFACE: u32 = u32::MAX;

/// A closed triangle surface in a clump's principal frame, relative to its
/// centre of mass, at the template's own size.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Surface {
    /// Vertices, m.
    pub vertices: Vec<DVec3>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl Surface {
    /// The surface of `solid` moved into the principal frame its `mass`
    /// properties give (where a clump of it keeps its member offsets).
    pub fn of_solid(solid: &Solid, mass: &MassProperties) -> Self {
        let to_principal = mass.axes.inverse();
        Surface {
            vertices: solid
                .vertices
                .iter()
                .map(|v| to_principal * (*v - mass.centroid))
                .collect(),
            triangles: solid.triangles.clone(),
        }
    }
}

/// A clump's surface and how much its clump enlarges it.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaledSurface {
    /// Shared by every clump of one template.
    pub surface: Arc<Surface>,
    /// Enlargement of this clump over the template.
    pub scale: f64,
}

/// The surfaces of a world's clumps: each distinct one stored once, and for
/// each clump which one it is and its enlargement.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ClumpSurfaces {
    /// The distinct surfaces.
    pub shapes: Vec<Surface>,
    /// Per clump: its index in `shapes`, or [`NO_SURFACE`].
    pub of_clump: Vec<u32>,
    /// Per clump: enlargement of its surface (1 where it has none).
    pub scale: Vec<f64>,
}

impl ClumpSurfaces {
    /// Index in `shapes` of clump `c`'s surface, if it has one.
    pub fn index_of(&self, c: usize) -> Option<usize> {
        let s = *self.of_clump.get(c)?;
        (s != NO_SURFACE).then_some(s as usize)
    }

    /// Surface and enlargement of clump `c`, if it has one.
    pub fn of(&self, c: usize) -> Option<(&Surface, f64)> {
        self.index_of(c).map(|s| (&self.shapes[s], self.scale[c]))
    }

    /// Records the surface of the next clump. A surface already stored (the
    /// same template, shared or equal) is referenced, not copied: `seen`
    /// remembers which shared surfaces this batch has stored, so a fill of
    /// thousands of stones compares each template once.
    pub fn push(&mut self, surface: Option<&ScaledSurface>, seen: &mut Vec<(*const Surface, u32)>) {
        let Some(s) = surface else {
            self.of_clump.push(NO_SURFACE);
            self.scale.push(1.0);
            return;
        };
        let ptr = Arc::as_ptr(&s.surface);
        let index = match seen.iter().find(|(p, _)| *p == ptr) {
            Some(&(_, i)) => i,
            None => {
                let i = match self.shapes.iter().position(|x| *x == *s.surface) {
                    Some(i) => i as u32,
                    None => {
                        self.shapes.push((*s.surface).clone());
                        (self.shapes.len() - 1) as u32
                    }
                };
                seen.push((ptr, i));
                i
            }
        };
        self.of_clump.push(index);
        self.scale.push(s.scale);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra(size: f64) -> Arc<Surface> {
        Arc::new(Surface {
            vertices: vec![
                DVec3::ZERO,
                DVec3::X * size,
                DVec3::Y * size,
                DVec3::Z * size,
            ],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        })
    }

    #[test]
    fn equal_surfaces_are_stored_once() {
        let (a, b) = (tetra(1.0), tetra(2.0));
        let mut all = ClumpSurfaces::default();
        let mut seen = Vec::new();
        let scaled = |s: &Arc<Surface>, scale| ScaledSurface {
            surface: Arc::clone(s),
            scale,
        };
        all.push(Some(&scaled(&a, 1.0)), &mut seen);
        all.push(None, &mut seen);
        all.push(Some(&scaled(&b, 0.5)), &mut seen);
        all.push(Some(&scaled(&a, 2.0)), &mut seen);
        // a later batch (a stage adding stones, a restored world) has
        // another Arc of an equal surface: still stored once
        all.push(Some(&scaled(&tetra(1.0), 3.0)), &mut Vec::new());
        assert_eq!(all.shapes.len(), 2);
        assert_eq!(all.of_clump, [0, NO_SURFACE, 1, 0, 0]);
        assert_eq!(all.of(3).map(|(_, k)| k), Some(2.0));
        assert_eq!(
            all.of(4).map(|(s, k)| (s.vertices[1], k)),
            Some((DVec3::X, 3.0))
        );
        assert!(all.of(1).is_none());
        assert!(all.of(9).is_none());
    }
}
