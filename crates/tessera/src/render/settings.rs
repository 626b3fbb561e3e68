//! How a frame is made (its settings, with documented defaults and limits) and what happened
//! while making it.

use crate::math::{Color, Vec3};
use crate::mode::modes;
use crate::raster::lines::LineSettings;
use crate::raster::{Cull, Interpolation};
use crate::scene::light::ShadowSettings;
use crate::shading::{NormalMode, ShadingModel};
use crate::texture::Filter;
use crate::{Error, Result};

modes! {
    /// How the rasterizer decides which surface a sample sees.
    #[derive(Default)]
    pub enum Visibility ("visibility") {
        /// The z-buffer: the nearest surface at each sample, in any drawing order.
        #[default]
        Zbuffer = "zbuffer" | "z-buffer" | "depth",
        /// A BSP tree: triangles drawn back to front (cut where they straddle a plane), the
        /// last drawn seen, no depth test (the painter's algorithm, exact where triangles do
        /// not intersect).
        Bsp = "bsp",
    }
}

modes! {
    /// Which backend finds the surfaces a frame sees.
    #[derive(Default)]
    pub enum Backend ("backend") {
        /// The rasterizer: triangles projected and scanned in tiles, a z-buffer, shadow maps.
        #[default]
        Raster = "raster" | "rasterizer",
        /// The ray tracer: a ray per sample through a BVH, shadow rays, traced mirror
        /// reflections.
        Raytrace = "raytrace" | "ray-trace" | "raytracer",
    }
}

/// Everything about how a frame is made, with documented defaults.
#[derive(Clone, Debug)]
pub struct RenderSettings {
    /// Image size in pixels (default 960×540).
    pub width: u32,
    pub height: u32,
    /// Samples per pixel, a perfect square N² taken on a regular N×N grid and averaged with a
    /// box filter (default 1: one sample at the pixel centre).
    pub spp: u32,
    pub normals: NormalMode,
    pub interpolation: Interpolation,
    pub cull: Cull,
    /// Replaces every material's shading model.
    pub shading_override: Option<ShadingModel>,
    /// Replaces every texture's filter.
    pub filter_override: Option<Filter>,
    /// Replaces every texture's maximum anisotropy (anisotropic and EWA filters).
    pub max_aniso: Option<f32>,
    /// Linear colour where nothing is drawn.
    pub background: Color,
    /// The ambient light c_a of Eq. 10.9.
    pub ambient: Color,
    /// Worker threads (None: rayon's default, one per core).
    pub threads: Option<usize>,
    /// Silhouettes, creases, boundaries, wireframe (§10.3.1): none by default.
    pub lines: LineSettings,
    /// Shadow maps (§11.4.4) for every light that has no set-up of its own (None: only lights
    /// with their own `shadow` cast shadows).
    pub shadows: Option<ShadowSettings>,
    /// The most samples (width × height × spp) this frame may have ([`MAX_SAMPLES`] unless
    /// the caller's limits say otherwise: `--max-samples`).
    pub max_samples: u64,
    /// The most memory the frame's large buffers may take, in bytes ([`MAX_MEMORY`] unless the
    /// caller says otherwise: `--max-memory`): shadow maps, transformed vertices, set-up
    /// triangles, the ray tracer's structure and the frame. A frame whose estimate is larger is
    /// refused before anything is allocated, naming what would not fit (`budget`).
    pub max_memory: u64,
    /// Exposure and tone map between the frame's linear radiance and the stored pixels
    /// (default none: [`super::display`]).
    pub display: super::display::Display,
    /// Which backend renders the frame (default the rasterizer).
    pub backend: Backend,
    /// The rasterizer's hidden-surface removal (default the z-buffer).
    pub visibility: Visibility,
    /// The ray tracer's spatial structure (default the BVH); every kind gives the same image.
    pub accel: crate::accel::AccelKind,
    /// The ray tracer's deepest chain of mirror reflections (default 4: a primary ray and four
    /// bounces); past it a reflection looks up the environment, as the rasterizer's do.
    pub max_depth: u32,
    /// The ray tracer's environment lighting: 0 (the default) uses the environment's SH
    /// irradiance, as the rasterizer does; N > 0 integrates it by Monte Carlo with N shadow
    /// rays a shading point (importance-sampled, stratified), so the scene's own occlusion
    /// of the environment is seen.
    pub env_samples: u32,
    /// Seeds the ray tracer's random choices (the jitter of its stratified samples), so that
    /// an image is the same on every run and for any number of threads (default 0).
    pub seed: u64,
    /// Shade the commonest simple materials with the specialised run shaders (default true).
    /// False takes the general per-sample path everywhere: the same image (the lit run
    /// shader's bit for bit, the unlit one's to float rounding), slower; for tests and
    /// comparisons.
    pub run_shaders: bool,
    /// Skip the instances and the clusters of triangles whose boxes lie outside the view
    /// frustum (default true). False draws everything (the same image, slower), for
    /// measuring the culling's gain.
    pub frustum_culling: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 960,
            height: 540,
            spp: 1,
            normals: NormalMode::Phong,
            interpolation: Interpolation::Perspective,
            cull: Cull::None,
            shading_override: None,
            filter_override: None,
            max_aniso: None,
            background: Vec3::new(0.02, 0.02, 0.03),
            ambient: Vec3::splat(0.1),
            threads: None,
            lines: LineSettings::default(),
            shadows: None,
            max_samples: MAX_SAMPLES,
            max_memory: MAX_MEMORY,
            display: Default::default(),
            backend: Backend::Raster,
            visibility: Visibility::Zbuffer,
            accel: crate::accel::AccelKind::Bvh,
            max_depth: 4,
            env_samples: 0,
            seed: 0,
            run_shaders: true,
            frustum_culling: true,
        }
    }
}

/// The default memory budget: 2 GiB, what a 2–4 GB machine can give a frame. The heaviest
/// benchmark scenes take a quarter of it (`big_mesh`: about 240 MB in all).
pub const MAX_MEMORY: u64 = 2 << 30;

/// The default most samples (width × height × spp) a frame may have: 2^28, about 16k×16k at
/// 1 spp, or 4K at 32 spp; the colour buffer of that many samples takes 3 GiB.
pub const MAX_SAMPLES: u64 = 1 << 28;
/// The most samples on one side of the sample grid (keeps fixed-point coordinates in range).
pub const MAX_SIDE: u64 = 32768;
/// The most environment samples a shading point may take.
pub const MAX_ENV_SAMPLES: u32 = 1 << 16;
/// The deepest chain of traced reflections a frame may ask for.
pub const MAX_DEPTH: u32 = 64;
/// Tile side in pixels.
pub const TILE: u32 = 32;

impl RenderSettings {
    /// The side N of the sample grid, or an error if `spp` is not a perfect square.
    pub fn grid(&self) -> Result<u32> {
        let n = (self.spp as f64).sqrt().round() as u32;
        if n == 0 || n * n != self.spp {
            return Err(Error::Parameter(format!(
                "spp must be a perfect square (1, 4, 9, 16, …): an N×N grid; got {}",
                self.spp
            )));
        }
        Ok(n)
    }

    pub fn validate(&self) -> Result<()> {
        let n = self.grid()?;
        if self.width == 0 || self.height == 0 {
            return Err(Error::Parameter(format!(
                "image size must be positive, got {}×{}",
                self.width, self.height
            )));
        }
        let samples = self.width as u64 * self.height as u64 * (n as u64 * n as u64);
        if samples > self.max_samples {
            return Err(Error::Parameter(format!(
                "{}×{} pixels at {} samples each is {samples} samples, more than the limit of {} (raise it with --max-samples)",
                self.width, self.height, self.spp, self.max_samples
            )));
        }
        if self.width as u64 * n as u64 > MAX_SIDE || self.height as u64 * n as u64 > MAX_SIDE {
            return Err(Error::Parameter(format!(
                "{}×{} pixels with a {n}×{n} sample grid is more than {MAX_SIDE} samples on a side",
                self.width, self.height
            )));
        }
        if let Some(st) = &self.shadows {
            st.validate()?;
        }
        if self.max_depth > MAX_DEPTH {
            return Err(Error::Parameter(format!(
                "the reflection depth is at most {MAX_DEPTH}, got {}",
                self.max_depth
            )));
        }
        if self.env_samples > MAX_ENV_SAMPLES {
            return Err(Error::Parameter(format!(
                "environment samples are at most {MAX_ENV_SAMPLES}, got {}",
                self.env_samples
            )));
        }
        if self.threads == Some(0) {
            return Err(Error::Parameter("threads must be at least 1".into()));
        }
        Ok(())
    }
}

/// Counts of what happened to the triangles of a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    pub triangles: usize,
    /// Triangles cut by the near/far planes or the guard band.
    pub clipped: usize,
    /// Triangles with a NaN or infinite vertex after transformation, skipped.
    pub non_finite: usize,
    /// Triangles that reached the rasterizer.
    pub rasterized: usize,
    pub samples_shaded: usize,
    /// Instances outside the view frustum, skipped whole.
    pub culled_instances: usize,
    /// Clusters of triangles (runs of a large mesh's index buffer) outside the view frustum
    /// within visible instances, skipped.
    pub culled_clusters: usize,
    /// Texels the texture filters read (for comparing their cost).
    pub texels_read: u64,
    /// Float-frame pixels whose colour came out NaN or infinite (from a value too large for
    /// f32 along the way): NaN channels were set to 0, infinite ones to ±65504.
    pub non_finite_pixels: usize,
}
