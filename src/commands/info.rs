//! `penumbra info`: what a scene holds and what its BVH cost.

use crate::Failure;
use crate::cli::InfoArgs;
use lighting::LightKind;
use tracer::Scene;

/// Prints the scene's triangles, materials, lights, bounds and BVH statistics.
pub fn info(args: &InfoArgs) -> Result<(), Failure> {
    let scene = Scene::load(&args.scene)?;
    let b = scene.bvh.stats();
    let g = scene.bvh.geometry();
    println!("scene       {}", scene.path.display());
    println!(
        "triangles   {} ({} degenerate dropped)",
        b.triangles, b.degenerate_dropped
    );
    println!("objects     {}", g.mesh_names.join(", "));
    println!(
        "materials   {}: {}",
        scene.materials.len(),
        scene.material_names.join(", ")
    );
    println!("lights      {}", scene.lights.len());
    for l in &scene.lights {
        let kind = match &l.light.kind {
            LightKind::Point { position, .. } => format!("point at {position}"),
            LightKind::Directional { direction } => format!("directional along {direction}"),
            LightKind::Spot {
                position,
                axis,
                cutoff_degrees,
                ..
            } => {
                format!("spot at {position} along {axis}, cutoff {cutoff_degrees}°")
            }
        };
        let shadows = if l.shadows { "" } else { ", shadowless" };
        println!(
            "  {:<10} {kind}, colour {}{shadows}",
            l.light.name, l.light.color
        );
    }
    match g.bounds() {
        Some((lo, hi)) => println!("bounds      {lo} .. {hi}"),
        None => println!("bounds      (empty)"),
    }
    println!(
        "bvh         {} nodes, depth {}, SAH cost {:.2}, built in {:.3} s; {} bytes BVH + {} bytes mesh ({:.1} bytes/triangle)",
        b.nodes,
        b.depth,
        b.sah_cost,
        b.build_time.as_secs_f64(),
        b.bvh_bytes,
        b.mesh_bytes,
        (b.bvh_bytes + b.mesh_bytes) as f64 / b.triangles.max(1) as f64
    );
    println!("load        {:.3} s", scene.load_time.as_secs_f64());
    for w in &scene.warnings {
        println!("warning     {w}");
    }
    Ok(())
}
