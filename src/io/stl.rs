//! STL files (ASCII or binary, through `stl_io`) as triangle soups in metres.

use glam::{DQuat, DVec3};

/// Reads the triangles of an STL file's bytes and places them: each vertex v
/// becomes `position + orientation · (scale · v)`.
pub fn read_placed(
    bytes: &[u8],
    scale: f64,
    orientation: DQuat,
    position: DVec3,
) -> Result<Vec<[DVec3; 3]>, String> {
    let mut cursor = std::io::Cursor::new(bytes);
    let reader = stl_io::create_stl_reader(&mut cursor)
        .map_err(|e| format!("not a readable STL file ({e})"))?;
    let mut soup = Vec::new();
    for (i, tri) in reader.enumerate() {
        let tri = tri.map_err(|e| format!("triangle {i} cannot be read ({e})"))?;
        let corners = tri.vertices.map(|v| {
            let v = DVec3::new(v.0[0] as f64, v.0[1] as f64, v.0[2] as f64);
            position + orientation * (scale * v)
        });
        if corners.iter().any(|c| !c.is_finite()) {
            return Err(format!("triangle {i} has a non-finite vertex"));
        }
        soup.push(corners);
    }
    if soup.is_empty() {
        return Err("the STL file has no triangles".into());
    }
    Ok(soup)
}

/// Binary STL bytes of a triangle soup, each vertex multiplied by `scale`
/// (metres to the file's units); facet normals from the winding.
pub fn soup_bytes(soup: &[[DVec3; 3]], scale: f64) -> Vec<u8> {
    let triangles: Vec<stl_io::Triangle> = soup
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|p| p * scale);
            let n = (b - a).cross(c - a).normalize().as_vec3();
            stl_io::Triangle {
                normal: stl_io::Normal::new(n.to_array()),
                vertices: [a, b, c].map(|p| stl_io::Vertex::new(p.as_vec3().to_array())),
            }
        })
        .collect();
    let mut bytes = Vec::new();
    stl_io::write_stl(&mut bytes, triangles.iter()).expect("writing to memory");
    bytes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_ascii_and_refuses_garbage() {
        let text = b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1000 0 0\nvertex 0 1000 0\nendloop\nendfacet\nendsolid t\n";
        let soup = read_placed(text, 1e-3, DQuat::IDENTITY, DVec3::Z).unwrap();
        assert_eq!(soup.len(), 1);
        assert_eq!(soup[0][1], DVec3::new(1.0, 0.0, 1.0));
        assert!(read_placed(b"solid x\nfacet oops", 1.0, DQuat::IDENTITY, DVec3::ZERO).is_err());
        assert!(read_placed(&[1, 2, 3], 1.0, DQuat::IDENTITY, DVec3::ZERO).is_err());
    }
}
