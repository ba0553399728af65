//! Mesh files (STL binary and ASCII, OBJ, COLLADA) as welded triangle meshes, read with
//! `mesh-loader`.

use nalgebra::Point3;
use std::collections::HashMap;
use std::path::Path;

/// Vertices and triangles (indices into the vertices) of a mesh file.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct MeshData {
    pub(crate) vertices: Vec<Point3<f64>>,
    pub(crate) triangles: Vec<[u32; 3]>,
}

/// Why a mesh could not be read.
#[derive(Debug)]
pub(crate) enum MeshReadError {
    /// No file at the path.
    Missing,
    /// The file is there but unreadable, not a mesh, or has no triangles.
    Unreadable(String),
}

/// Reads every mesh of the file into one mesh, welding the vertices that mesh-loader
/// repeats per triangle back into one vertex each.
///
/// Material files (`.mtl`) are not read: collision needs no colours, and a missing one
/// must not fail a robot.
pub(crate) fn read(path: &Path) -> Result<MeshData, MeshReadError> {
    if !path.is_file() {
        return Err(MeshReadError::Missing);
    }
    let reader = |p: &Path| {
        if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("mtl")) {
            Ok(Vec::new())
        } else {
            std::fs::read(p)
        }
    };
    let loader = mesh_loader::Loader::default();
    let scene = loader
        .load_with_reader(path, reader)
        .map_err(|e| MeshReadError::Unreadable(e.to_string()))?;
    let mesh = weld(&scene.meshes);
    if mesh.triangles.is_empty() {
        return Err(MeshReadError::Unreadable(
            "the file has no triangles".into(),
        ));
    }
    Ok(mesh)
}

/// One indexed mesh from mesh-loader's meshes: identical positions become one vertex.
/// Each mesh's indices are offset by the vertices before it (mesh-loader's own `merge`
/// offsets by the last face's index instead, which is only right for triangle soups).
fn weld(meshes: &[mesh_loader::Mesh]) -> MeshData {
    let mut index: HashMap<[u32; 3], u32> = HashMap::new();
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for mesh in meshes {
        let mut local = Vec::with_capacity(mesh.vertices.len());
        for v in &mesh.vertices {
            // -0.0 and 0.0 are one position.
            let key = v.map(|c| if c == 0.0 { 0 } else { c.to_bits() });
            let next = u32::try_from(vertices.len()).unwrap_or(u32::MAX);
            let i = *index.entry(key).or_insert_with(|| {
                vertices.push(Point3::new(
                    f64::from(v[0]),
                    f64::from(v[1]),
                    f64::from(v[2]),
                ));
                next
            });
            local.push(i);
        }
        let n = local.len();
        triangles.extend(mesh.faces.iter().filter_map(|f| {
            let get = |k: u32| local.get(k as usize).copied().filter(|_| (k as usize) < n);
            Some([get(f[0])?, get(f[1])?, get(f[2])?])
        }));
    }
    MeshData {
        vertices,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let path = std::env::temp_dir().join(format!("reach_mesh_{}_{name}", std::process::id()));
        std::fs::write(&path, bytes).unwrap();
        path
    }

    const TETRA_ASCII: &str = "solid t
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 1 0 0
vertex 0 1 0
endloop
endfacet
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 0 1 0
vertex 0 0 1
endloop
endfacet
endsolid t
";

    #[test]
    fn ascii_stl_is_welded() {
        let path = temp("t.stl", TETRA_ASCII.as_bytes());
        let mesh = read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(mesh.vertices.len(), 4);
        assert_eq!(mesh.triangles.len(), 2);
        assert_eq!(mesh.triangles[0][0], mesh.triangles[1][0]);
    }

    #[test]
    fn binary_stl_reads() {
        let tri: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 3.0, 0.0]];
        let mut bytes = vec![0u8; 80];
        bytes.extend(1u32.to_le_bytes());
        bytes.extend([0u8; 12]);
        for v in tri {
            for c in v {
                bytes.extend(c.to_le_bytes());
            }
        }
        bytes.extend([0u8; 2]);
        let path = temp("b.stl", &bytes);
        let mesh = read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(mesh.triangles, vec![[0, 1, 2]]);
        assert_eq!(mesh.vertices[2], Point3::new(0.0, 3.0, 0.0));
    }

    #[test]
    fn missing_and_garbage_files_are_told_apart() {
        let missing = std::env::temp_dir().join("reach_no_such_mesh.stl");
        assert!(matches!(read(&missing), Err(MeshReadError::Missing)));
        let path = temp("junk.dae", b"this is not collada");
        assert!(matches!(read(&path), Err(MeshReadError::Unreadable(_))));
        std::fs::remove_file(&path).unwrap();
    }
}
