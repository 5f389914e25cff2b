//! The command line, declared with clap.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// A fast CPU ray tracer for the classic local lighting model, with ray-traced shadows.
#[derive(Parser)]
#[command(name = "penumbra", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Render a scene to a PNG (tone-mapped) or OpenEXR (linear, every layer) file.
    Render(RenderArgs),
    /// Render once and show shadowed, unshadowed and their difference side by side.
    Compare(CompareArgs),
    /// Print a scene's triangles, materials, lights, bounds and BVH statistics.
    Info(InfoArgs),
    /// Measure rays per second on a mesh or scene, with the Embree peer's workloads.
    Bench(crate::bench::BenchArgs),
    /// Put together EXR parts rendered with `--region` into the whole image (EXR or PNG).
    Assemble(AssembleArgs),
}

/// `penumbra assemble`.
#[derive(Args)]
pub struct AssembleArgs {
    /// The whole image: `.exr`, or `.png` (tone-mapped as the scene says).
    #[arg(long, short)]
    pub output: PathBuf,
    /// The parts: EXR files of one scene, seed and sample count whose regions tile the image.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
}

/// The most worker threads `--threads` accepts: a thousand already take a second to start.
pub const MAX_THREADS: usize = 1024;

/// A `--threads` value: 0 (one per core) to [`MAX_THREADS`].
pub fn thread_count(s: &str) -> Result<usize, String> {
    s.parse::<usize>()
        .ok()
        .filter(|&n| n <= MAX_THREADS)
        .ok_or_else(|| format!("expected 0 (one per core) to {MAX_THREADS} threads"))
}

/// Where loaded meshes and built BVHs are kept between runs.
#[derive(Args, Clone)]
pub struct CacheArgs {
    /// Keep loaded meshes and built BVHs in DIR (default: $XDG_CACHE_HOME/penumbra, else
    /// ~/.cache/penumbra), so that a scene rendered again skips loading and building.
    #[arg(long, value_name = "DIR")]
    pub cache: Option<PathBuf>,
    /// Neither read nor write the cache.
    #[arg(long, conflicts_with = "cache")]
    pub no_cache: bool,
}

impl CacheArgs {
    /// The cache chosen, if any.
    pub fn cache(&self) -> Option<geometry::Cache> {
        if self.no_cache {
            return None;
        }
        self.cache
            .clone()
            .or_else(geometry::Cache::default_dir)
            .map(geometry::Cache::new)
    }
}

/// Settings shared by `render` and `compare`.
#[derive(Args, Clone)]
pub struct RenderSettings {
    /// The scene file (TOML), or a mesh (`.obj`, `.ply`, gzipped or not) to see from a default
    /// view: the `bench` camera and light, the mesh's MTL materials.
    pub scene: PathBuf,
    #[command(flatten)]
    pub cache: CacheArgs,
    /// Image width in pixels (overrides the scene).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels (overrides the scene).
    #[arg(long)]
    pub height: Option<u32>,
    /// Samples per pixel (overrides the scene).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Worker threads, 0 to 1024 (default 0: one per core).
    #[arg(long, default_value_t = 0, value_parser = thread_count)]
    pub threads: usize,
    /// Seed of the sample jitter (overrides the scene).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Mirror and glass bounces followed, 0 to 64 (overrides the scene's `max_depth`).
    #[arg(long)]
    pub max_depth: Option<u32>,
    /// How texture maps are read: mipmap, bilinear or off (overrides the scene's `textures`).
    #[arg(long)]
    pub textures: Option<tracer::TextureMode>,
    /// Exposure in stops for PNG output (overrides the scene).
    #[arg(long, allow_hyphen_values = true)]
    pub exposure: Option<f32>,
    /// No progress bar and no summary (warnings are still printed).
    #[arg(long, short)]
    pub quiet: bool,
    /// BVH build preset, morton (penumbra's own) then obvhs's fastest to very-slow (default:
    /// morton for a frame of fewer than 32 rays per triangle, where its quicker build outweighs
    /// its slower rays; fast below 256; else medium).
    #[arg(long, value_parser = |s: &str| s.parse::<geometry::BuildPreset>())]
    pub bvh_preset: Option<geometry::BuildPreset>,
}

/// `penumbra render`.
#[derive(Args)]
pub struct RenderArgs {
    #[command(flatten)]
    pub common: RenderSettings,
    /// Output file, `.png` or `.exr` (default: the scene's name with `.png`).
    #[arg(long, short)]
    pub output: Option<PathBuf>,
    /// Cast no shadow rays: every light reaches every point.
    #[arg(long)]
    pub no_shadows: bool,
    /// An EXR's compression: none, rle, zip (the default, as pbrt and Blender write) or piz.
    #[arg(long, default_value = "zip", value_parser = |s: &str| s.parse::<tracer::ExrCompression>())]
    pub exr_compression: tracer::ExrCompression,
    /// Write an EXR's layers as 16-bit floats.
    #[arg(long)]
    pub half: bool,
    /// Render only the pixels [X0, X1) × [Y0, Y1), as `X0,Y0,X1,Y1`, into an EXR whose data
    /// window they are (the same bits as those pixels of the whole render); see `assemble`.
    #[arg(long, value_parser = |s: &str| s.parse::<tracer::Region>())]
    pub region: Option<tracer::Region>,
}

/// `penumbra compare`.
#[derive(Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub common: RenderSettings,
    /// Output PNG (default: the scene's name with `-compare.png`).
    #[arg(long, short)]
    pub output: Option<PathBuf>,
}

/// `penumbra info`.
#[derive(Args)]
pub struct InfoArgs {
    /// The scene file (TOML), or a mesh (`.obj`, `.ply`, gzipped or not) to see from a default
    /// view: the `bench` camera and light, the mesh's MTL materials.
    pub scene: PathBuf,
    #[command(flatten)]
    pub cache: CacheArgs,
    /// obvhs build preset (default: the one `render` picks for the scene as its file gives it).
    #[arg(long, value_parser = |s: &str| s.parse::<geometry::BuildPreset>())]
    pub bvh_preset: Option<geometry::BuildPreset>,
}
