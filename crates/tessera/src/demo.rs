//! The built-in demo scene: a sphere, a torus and a ground plane carrying the numbered test
//! image (Figure 11.4), all generated in code, so `tessera render -o demo.png` needs no files.
//! It is an ordinary scene file, kept as text so it also documents the format.

use crate::io::scene::{parse_scene, SceneDescription};
use crate::io::Limits;
use crate::Result;
use std::path::Path;

/// The demo scene's source.
pub const DEMO_SCENE: &str = r#"# tessera's built-in demo scene.
[render]
width = 960
height = 540
spp = 4
background = [0.05, 0.06, 0.09]
ambient = [0.10, 0.10, 0.12]

[camera]
eye = [0.0, 2.4, 6.2]
target = [0.0, 0.5, 0.0]
yfov_deg = 40
znear = 0.1
zfar = 100

[[light]]
type = "directional"
direction = [-0.4, -1.0, -0.6]
color = [1.0, 0.96, 0.9]
intensity = 0.9

[[light]]
type = "point"
position = [3.0, 2.5, 3.0]
color = [0.45, 0.55, 1.0]
intensity = 5.0

[[material]]
name = "ground"
model = "lambert"
[material.texture]
builtin = "test-image"
size = 1024
squares = 10
filter = "aniso"
wrap = "repeat"

[[material]]
name = "red-plastic"
model = "blinn-phong"
base_color = [0.70, 0.06, 0.05]
specular = 0.5
shininess = 80

[[material]]
name = "gold"
model = "phong"
base_color = [1.0, 0.71, 0.29]
metal = true
shininess = 40

[[object]]
shape = "plane"
size = 8.0
material = "ground"

[[object]]
shape = "sphere"
radius = 0.8
translate = [-1.2, 0.8, 0.0]
material = "red-plastic"

[[object]]
shape = "torus"
major = 0.6
minor = 0.22
translate = [1.25, 0.75, 0.2]
rotate_deg = [65.0, 0.0, 20.0]
material = "gold"
"#;

/// The demo scene, ready to render.
pub fn demo_scene() -> Result<SceneDescription> {
    parse_scene(
        DEMO_SCENE,
        Path::new("<built-in demo>"),
        Path::new("."),
        &Limits::default(),
    )
}
