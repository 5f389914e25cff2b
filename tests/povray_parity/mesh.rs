//! The parity scene's meshes in both programs' formats: an OBJ file for penumbra, a `mesh2` for
//! POV-Ray (mirrored z → −z into its left-handed frame).

use std::fmt::Write;

/// A triangle mesh: its vertices and its triangles' vertex indices.
pub struct Mesh {
    pub v: Vec<[f64; 3]>,
    /// Texture coordinates per vertex, or none.
    pub uv: Vec<[f64; 2]>,
    /// Normals per vertex (shaded smooth), or none (flat).
    pub n: Vec<[f64; 3]>,
    pub f: Vec<[usize; 3]>,
}

/// A generated shape moved to `at`, its texture coordinates (if `uv_scale` is given) scaled,
/// its normals kept if `smooth`.
pub fn placed(m: geometry::Mesh, at: [f64; 3], uv_scale: Option<f64>, smooth: bool) -> Mesh {
    let v = m
        .positions
        .iter()
        .map(|p| [0, 1, 2].map(|k| f64::from(p[k]) + at[k]));
    let uv = uv_scale.and_then(|k| {
        let uvs = m.uvs.as_ref()?;
        Some(
            uvs.iter()
                .map(|t| [f64::from(t.x) * k, f64::from(t.y) * k])
                .collect(),
        )
    });
    let n = match (smooth, &m.normals) {
        (true, Some(n)) => n.iter().map(|n| n.to_array().map(f64::from)).collect(),
        _ => vec![],
    };
    Mesh {
        v: v.collect(),
        uv: uv.unwrap_or_default(),
        n,
        f: m.triangles.iter().map(|t| t.map(|i| i as usize)).collect(),
    }
}

/// The mesh as an OBJ file.
pub fn obj(m: &Mesh) -> String {
    let mut s = String::new();
    for p in &m.v {
        writeln!(s, "v {} {} {}", p[0], p[1], p[2]).unwrap();
    }
    for t in &m.uv {
        writeln!(s, "vt {} {}", t[0], t[1]).unwrap();
    }
    for n in &m.n {
        writeln!(s, "vn {} {} {}", n[0], n[1], n[2]).unwrap();
    }
    let corner = |i: usize| match (m.uv.is_empty(), m.n.is_empty()) {
        (true, true) => format!("{}", i + 1),
        (false, true) => format!("{0}/{0}", i + 1),
        (true, false) => format!("{0}//{0}", i + 1),
        (false, false) => format!("{0}/{0}/{0}", i + 1),
    };
    for t in &m.f {
        writeln!(s, "f {} {} {}", corner(t[0]), corner(t[1]), corner(t[2])).unwrap();
    }
    s
}

/// penumbra's shading of the mesh: smooth with its normals, else flat.
pub fn shading(m: &Mesh) -> &'static str {
    if m.n.is_empty() { "flat" } else { "smooth" }
}

/// A point in POV-Ray's left-handed frame.
pub fn pov(p: [f64; 3]) -> String {
    format!("<{}, {}, {}>", p[0], p[1], -p[2])
}

/// The mesh as a POV-Ray `mesh2` with `texture` and then any object modifiers (no normals:
/// flat, as `shading = "flat"`).
pub fn mesh2(m: &Mesh, texture: &str) -> String {
    let points: Vec<String> = m.v.iter().map(|&p| pov(p)).collect();
    let faces: Vec<String> =
        m.f.iter()
            .map(|t| format!("<{}, {}, {}>", t[0], t[1], t[2]))
            .collect();
    let uv = match m.uv.is_empty() {
        true => String::new(),
        false => {
            let uv: Vec<String> =
                m.uv.iter()
                    .map(|t| format!("<{}, {}>", t[0], t[1]))
                    .collect();
            format!("uv_vectors {{ {}, {} }} ", uv.len(), uv.join(", "))
        }
    };
    let (normals, normal_indices) = match m.n.is_empty() {
        true => (String::new(), String::new()),
        false => {
            let n: Vec<String> = m.n.iter().map(|&n| pov(n)).collect();
            (
                format!("normal_vectors {{ {}, {} }} ", n.len(), n.join(", ")),
                format!(
                    "normal_indices {{ {}, {} }} ",
                    faces.len(),
                    faces.join(", ")
                ),
            )
        }
    };
    let uv_indices = match m.uv.is_empty() {
        true => String::new(),
        false => format!(
            "uv_indices {{ {}, {} }} uv_mapping ",
            faces.len(),
            faces.join(", ")
        ),
    };
    format!(
        "mesh2 {{ vertex_vectors {{ {}, {} }} {normals}{uv}face_indices {{ {}, {} }} {normal_indices}{uv_indices}{texture} }}\n",
        points.len(),
        points.join(", "),
        faces.len(),
        faces.join(", ")
    )
}
