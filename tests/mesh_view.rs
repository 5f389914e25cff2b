//! A mesh named where a scene is expected (`penumbra render cube.obj`): seen from the default
//! view (its box centre in the middle of the picture, lit by one light casting shadows), named
//! after the mesh by default, and a mesh with nothing to see is a clear error.

mod common;

use common::{penumbra, stderr};
use std::process::Command;

/// A cube of side 2 around (5, −3, 7), its faces wound outwards, with an MTL giving it a red
/// diffuse colour.
const CUBE: &str = "mtllib cube.mtl\nusemtl red\n\
    v 4 -4 6\nv 6 -4 6\nv 6 -2 6\nv 4 -2 6\nv 4 -4 8\nv 6 -4 8\nv 6 -2 8\nv 4 -2 8\n\
    f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 4 8 7\nf 4 7 3\n\
    f 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6\n";

#[test]
fn a_mesh_renders_from_the_default_view_with_its_own_materials() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("cube.obj"), CUBE).unwrap();
    std::fs::write(dir.path().join("cube.mtl"), "newmtl red\nKd 0.8 0 0\n").unwrap();
    // Run in the folder, so that the default output lands there.
    let o = Command::new(env!("CARGO_BIN_EXE_penumbra"))
        .current_dir(dir.path())
        .args([
            "render", "cube.obj", "--width", "64", "--height", "48", "--spp", "1",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 light;"), "{}", stderr(&o));
    let img = image::open(dir.path().join("cube.png")).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (64, 48));
    // The camera looks at the box's centre, inside the cube: the middle pixel sees a lit red
    // face (diffuse light on top of the ambient's 0.1 × 0.8), the corners the black background.
    let [r, g, b] = img.get_pixel(32, 24).0;
    assert!(r > 60 && g == 0 && b == 0, "middle {r} {g} {b}");
    for (x, y) in [(0, 0), (63, 0), (0, 47), (63, 47)] {
        assert_eq!(img.get_pixel(x, y).0, [0, 0, 0], "corner {x} {y}");
    }
    let info = penumbra(&["info", dir.path().join("cube.obj").to_str().unwrap()]);
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(info.status.success(), "{}", stderr(&info));
    assert!(
        text.contains("triangles   12") && text.contains("materials   1: red"),
        "{text}"
    );
}

/// Renders a file named `name` holding `content`, expecting an input error (exit 2) and no
/// output written; the error's text.
fn render_error(name: &str, content: &str) -> (String, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join(name);
    std::fs::write(&file, content).unwrap();
    let out = dir.path().join("out.png");
    let o = penumbra(&[
        "render",
        file.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!out.exists(), "{err}");
    (err, file)
}

#[test]
fn a_mesh_with_nothing_to_see_is_an_error_naming_it_and_writes_nothing() {
    let (err, _) = render_error("point.obj", "v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n");
    assert!(
        err.contains("point.obj") && err.contains("no view of the mesh"),
        "{err}"
    );
}

#[test]
fn a_model_format_penumbra_does_not_read_is_named_with_what_it_reads() {
    let (err, _) = render_error("part.stl", "solid part\nendsolid part\n");
    assert!(
        err.contains("part.stl") && err.contains(".stl") && err.contains(".obj"),
        "{err}"
    );
}

#[test]
fn a_broken_mesh_is_reported_at_its_own_line_not_at_a_scene_line() {
    let (err, mesh) = render_error("bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 9\n");
    assert!(
        err.starts_with(&format!("error: {}:3: ", mesh.display())),
        "{err}"
    );
    assert!(!err.contains("objects[0]"), "{err}");
}
