//! Legacy VTK files (ASCII POLYDATA) for ParaView: particles with radius,
//! velocity and force; contacts as lines with their force; walls as
//! surfaces; clump poses.

use std::fmt::Write as _;

use glam::DVec3;

use crate::dem::{WallShape, World};

fn header(title: &str) -> String {
    format!("# vtk DataFile Version 3.0\n{title}\nASCII\nDATASET POLYDATA\n")
}

fn points(out: &mut String, pts: &[DVec3]) {
    writeln!(out, "POINTS {} double", pts.len()).unwrap();
    for p in pts {
        writeln!(out, "{} {} {}", p.x, p.y, p.z).unwrap();
    }
}

fn vectors(out: &mut String, name: &str, v: &[DVec3]) {
    writeln!(out, "VECTORS {name} double").unwrap();
    for p in v {
        writeln!(out, "{} {} {}", p.x, p.y, p.z).unwrap();
    }
}

fn scalars(out: &mut String, name: &str, v: impl Iterator<Item = f64>) {
    writeln!(out, "SCALARS {name} double 1\nLOOKUP_TABLE default").unwrap();
    for x in v {
        writeln!(out, "{x}").unwrap();
    }
}

/// Points, one vertex cell each, and the start of their point data.
fn point_cloud(out: &mut String, pts: &[DVec3]) {
    let n = pts.len();
    points(out, pts);
    writeln!(out, "VERTICES {n} {}", 2 * n).unwrap();
    for i in 0..n {
        writeln!(out, "1 {i}").unwrap();
    }
    writeln!(out, "POINT_DATA {n}").unwrap();
}

/// Bodies as points: radius, velocity, force, id (scene order).
pub fn particles(world: &World) -> String {
    let b = &world.spheres;
    let n = b.len();
    let mut out = header(&format!("ballast particles, step {}", world.steps()));
    point_cloud(&mut out, &b.position);
    scalars(&mut out, "radius", b.radius.iter().copied());
    scalars(&mut out, "id", (0..n).map(|i| i as f64));
    vectors(&mut out, "velocity", &b.velocity);
    vectors(&mut out, "angular_velocity", &b.angular_velocity);
    vectors(&mut out, "force", &b.force);
    out
}

/// Contacts as lines, `ends` two points per line, each with its force
/// (what [`crate::measure::chains`] gives: the load paths between body
/// centroids and from a centroid to its wall contact point).
pub fn contacts(step: u64, ends: &[DVec3], force: &[DVec3]) -> String {
    let m = force.len();
    let mut out = header(&format!("ballast contacts, step {step}"));
    points(&mut out, ends);
    writeln!(out, "LINES {m} {}", 3 * m).unwrap();
    for c in 0..m {
        writeln!(out, "2 {} {}", 2 * c, 2 * c + 1).unwrap();
    }
    writeln!(out, "CELL_DATA {m}").unwrap();
    scalars(
        &mut out,
        "force_magnitude",
        force.iter().map(|f| f.length()),
    );
    vectors(&mut out, "force", force);
    out
}

/// Walls as surfaces: meshes as their triangles, planes as the square patch
/// that covers the domain, with the wall index as cell data (withdrawn walls
/// left out).
pub fn walls(world: &World) -> String {
    let domain = &world.config.domain;
    let centre = 0.5 * (domain.min + domain.max);
    let half = 0.5 * domain.size().length();
    let mut pts = Vec::new();
    let mut polys: Vec<Vec<usize>> = Vec::new();
    let mut owner = Vec::new();
    let present = world
        .walls
        .iter()
        .enumerate()
        .filter(|(_, w)| !w.is_withdrawn());
    for (w, wall) in present {
        match &wall.shape {
            WallShape::Plane { .. } => {
                let (p, n) = wall.plane().expect("a plane");
                let foot = centre - n * (centre - p).dot(n);
                let (u, v) = n.any_orthonormal_pair();
                let start = pts.len();
                for (a, c) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    pts.push(foot + (u * a + v * c) * half);
                }
                polys.push((start..start + 4).collect());
                owner.push(w);
            }
            WallShape::Mesh(mesh) => {
                let start = pts.len();
                pts.extend(&mesh.world);
                for t in &mesh.triangles {
                    polys.push(t.iter().map(|&i| start + i as usize).collect());
                    owner.push(w);
                }
            }
        }
    }
    let mut out = header(&format!("ballast walls, step {}", world.steps()));
    points(&mut out, &pts);
    let size: usize = polys.iter().map(|p| p.len() + 1).sum();
    writeln!(out, "POLYGONS {} {size}", polys.len()).unwrap();
    for p in &polys {
        write!(out, "{}", p.len()).unwrap();
        for i in p {
            write!(out, " {i}").unwrap();
        }
        out.push('\n');
    }
    writeln!(out, "CELL_DATA {}", polys.len()).unwrap();
    scalars(&mut out, "wall", owner.iter().map(|&w| w as f64));
    out
}

/// Clump poses as points at the centres of mass, with their principal axes,
/// velocity and mass (their member spheres are in the particles file).
pub fn clumps(world: &World) -> String {
    let c = &world.clumps;
    let n = c.len();
    let mut out = header(&format!("ballast clumps, step {}", world.steps()));
    point_cloud(&mut out, &c.motion.position);
    scalars(&mut out, "mass", c.mass.iter().copied());
    for (k, name) in ["axis_1", "axis_2", "axis_3"].iter().enumerate() {
        let axes: Vec<DVec3> = c
            .motion
            .orientation
            .iter()
            .map(|q| *q * DVec3::AXES[k])
            .collect();
        vectors(&mut out, name, &axes);
    }
    vectors(&mut out, "velocity", &c.motion.velocity);
    let spin: Vec<DVec3> = (0..n).map(|k| c.angular_velocity(k)).collect();
    vectors(&mut out, "angular_velocity", &spin);
    out
}
