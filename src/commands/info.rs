//! `penumbra info`: what a scene holds and what its BVH cost.

use crate::Failure;
use crate::cli::InfoArgs;
use lighting::{Illumination, LightKind, Shape, SpotFalloff};

/// Prints the scene's triangles, materials, lights, bounds and BVH statistics.
pub fn info(args: &InfoArgs) -> Result<(), Failure> {
    // The tree `render` builds for the scene as its file gives it.
    let choose = |s: &tracer::Settings, lights: &[tracer::SceneLight], triangles: usize| {
        super::preset_for(args.bvh_preset, s, lights, true, triangles)
    };
    let scene = super::mesh_scene::load(&args.scene, args.cache.cache().as_ref(), choose)?;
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
                falloff,
                ..
            } => {
                let falloff = match falloff {
                    SpotFalloff::Textbook { exponent } => format!("exponent {exponent}"),
                    SpotFalloff::Smooth { inner_degrees } => {
                        format!("smooth from {inner_degrees}°")
                    }
                    SpotFalloff::Smoothstep {
                        exponent,
                        inner_degrees,
                    } => format!("exponent {exponent}, smoothstep from {inner_degrees}°"),
                };
                format!("spot at {position} along {axis}, cutoff {cutoff_degrees}°, {falloff}")
            }
        };
        let shadows = if l.shadows { "" } else { ", shadowless" };
        let shape = l.light.area.as_ref().map_or(String::new(), |a| {
            let shape = match &a.shape {
                Shape::Sphere { radius } => format!("sphere of radius {radius}"),
                Shape::Disk { radius, normal } => {
                    format!("disk of radius {radius} facing {normal}")
                }
                Shape::Rect { edges } => format!("rect with edges {} and {}", edges[0], edges[1]),
                Shape::Triangles(_) => "glowing mesh".to_string(),
            };
            let mode = match a.illumination {
                Illumination::Centre => "centre",
                Illumination::Shape => "shape",
                Illumination::Mean => "mean",
            };
            let grid = a
                .grid
                .map_or(String::new(), |[n1, n2]| format!(" on a {n1} × {n2} grid"));
            format!(
                ", {shape}, {} samples{grid}, {mode} illumination",
                a.samples
            )
        });
        println!(
            "  {:<10} {kind}, colour {}{shadows}{shape}",
            l.light.name, l.light.color
        );
    }
    match g.bounds() {
        Some((lo, hi)) => println!("bounds      {lo} .. {hi}"),
        None => println!("bounds      (empty)"),
    }
    println!(
        "bvh         {} nodes, depth {}, SAH cost {:.2}, {} in {:.3} s; {} bytes BVH + {} bytes mesh ({:.1} bytes/triangle)",
        b.nodes,
        b.depth,
        b.sah_cost,
        if b.cached {
            "read from the cache"
        } else {
            "built"
        },
        b.build_time.as_secs_f64(),
        b.bvh_bytes,
        b.mesh_bytes,
        (b.bvh_bytes + b.mesh_bytes) as f64 / b.triangles.max(1) as f64
    );
    println!("load        {:.3} s", scene.load_time.as_secs_f64());
    let t = &scene.textures;
    if t.count > 0 {
        println!(
            "textures    {} images, {} bytes with their mip-maps, loaded in {:.3} s",
            t.count,
            t.bytes,
            t.time.as_secs_f64()
        );
    }
    let frames = scene.texture_frame_bytes();
    let total = b.bvh_bytes + b.mesh_bytes + t.bytes + frames;
    let mib = |n: usize| n as f64 / (1024.0 * 1024.0);
    let lanes = b.bvh_bytes - b.node_bytes - b.leaf_bytes;
    println!(
        "memory      {:.1} MiB in all: BVH nodes {:.1}, leaf triangles {:.1}, their attributes in tree order {:.1}, the scene's vertices and triangles {:.1}, textures {:.1}, the triangles' texture frames {:.1}",
        mib(total),
        mib(b.node_bytes),
        mib(b.leaf_bytes),
        mib(lanes),
        mib(b.mesh_bytes),
        mib(t.bytes),
        mib(frames)
    );
    if let Some(kib) = peak_resident_kib() {
        println!(
            "peak        {:.1} MiB resident (the loader's and the build's temporaries included)",
            kib as f64 / 1024.0
        );
    }
    for w in &scene.warnings {
        println!("warning     {w}");
    }
    Ok(())
}

/// The process's peak resident memory (Linux's VmHWM), in KiB.
fn peak_resident_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
