//! Scenes: a graph of nodes carrying transforms, meshes, cameras and lights (the scene graph of
//! chapter 12), the materials the meshes use, and [`Scene::flatten`], which composes node
//! transforms into a draw list in world space.

pub mod camera;
pub mod finite;
pub mod guides;
pub mod light;
pub mod material;

pub use camera::{Camera, Projection};
pub use light::{Light, LightKind};
pub use material::{Material, ProceduralBinding, ShadingModel, TextureBinding};

use crate::math::{Aabb, Mat3, Mat4, Vec3};
use crate::mesh::Mesh;
use crate::{Error, Result};
use std::sync::Arc;

/// One mesh drawn with one material (a glTF primitive).
#[derive(Clone, Debug)]
pub struct Primitive {
    pub mesh: Arc<Mesh>,
    pub material: Arc<Material>,
}

/// A node of the scene graph. Its `local` transform maps its own space to its parent's.
#[derive(Clone, Debug, Default)]
pub struct Node {
    pub name: String,
    pub local: Mat4,
    pub children: Vec<usize>,
    pub primitives: Vec<Primitive>,
    pub camera: Option<Camera>,
    pub light: Option<Light>,
}

/// A scene graph. `roots` index into `nodes`.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    pub nodes: Vec<Node>,
    pub roots: Vec<usize>,
    /// Polylines and points a file holds besides its triangles (OBJ `l` and `p`), in the
    /// roots' space, each with its colour: drawn by the line renderer (a point as a dot at
    /// the line width), never triangulated.
    pub polylines: Vec<(Vec<Vec3>, crate::math::Color)>,
    pub points: Vec<(Vec3, crate::math::Color)>,
}

/// A primitive placed in the world.
#[derive(Clone, Debug)]
pub struct Instance {
    pub mesh: Arc<Mesh>,
    pub material: Arc<Material>,
    /// Object → world.
    pub model: Mat4,
    /// Transforms normals: the inverse transpose of the model matrix's linear part.
    pub normal_matrix: Mat3,
    /// World → object (the inverse of `model`), for object-space texture coordinates.
    pub object_from_world: Mat4,
}

impl Instance {
    pub fn new(mesh: Arc<Mesh>, material: Arc<Material>, model: Mat4) -> Instance {
        let mut i = Instance {
            mesh,
            material,
            model,
            normal_matrix: Mat3::IDENTITY,
            object_from_world: Mat4::IDENTITY,
        };
        i.set_model(model);
        i
    }

    /// Sets the model matrix and the matrices derived from it.
    pub fn set_model(&mut self, model: Mat4) {
        self.model = model;
        let nm = Mat3::from_mat4(model).inverse().transpose();
        self.normal_matrix = if nm.is_finite() { nm } else { Mat3::IDENTITY };
        let inv = model.inverse();
        self.object_from_world = if inv.is_finite() { inv } else { Mat4::IDENTITY };
    }
}

/// A camera placed in the world.
#[derive(Clone, Debug)]
pub struct PlacedCamera {
    pub camera: Camera,
    /// Camera → world (the camera node's world transform).
    pub world_from_camera: Mat4,
}

/// What one frame draws: everything in world space.
///
/// # Example
///
/// A scene built in code: a ground plane and a cube, each an instance of a shared mesh with its
/// own material and transform, and a point light.
///
/// ```
/// use std::sync::Arc;
/// use tessera::math::{Mat4, Vec3, Vec4};
/// use tessera::scene::{DrawList, Instance, Light, Material};
///
/// let red = Arc::new(Material { base_color: Vec4::new(0.8, 0.1, 0.1, 1.0), ..Default::default() });
/// let grey = Arc::new(Material::default());
/// let mut draw = DrawList::default();
/// draw.instances.push(Instance::new(Arc::new(tessera::mesh::generate::plane(4.0, 1, 1.0)), grey, Mat4::IDENTITY));
/// draw.instances.push(Instance::new(
///     Arc::new(tessera::mesh::generate::cube(1.0)),
///     red,
///     Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0)),
/// ));
/// draw.lights.push(Light::point(Vec3::new(2.0, 3.0, 2.0), Vec3::ONE, 10.0));
/// assert_eq!(draw.triangle_count(), 2 + 12);
/// let b = draw.bounds();
/// assert_eq!((b.min.y, b.max.y), (0.0, 1.0));
/// ```
#[derive(Clone, Debug, Default)]
pub struct DrawList {
    pub instances: Vec<Instance>,
    /// Lights with position and direction in world space.
    pub lights: Vec<Light>,
    /// Cameras in the order the graph was walked.
    pub cameras: Vec<PlacedCamera>,
    /// Extra world-space line segments with their colours, always drawn (depth-tested like
    /// the frame's feature lines, at their width): for annotating meshes.
    pub lines: Vec<(Vec3, Vec3, crate::math::Color)>,
    /// Light from far away by direction (§11.4.5): background, reflections, diffuse light.
    pub environment: Option<Arc<crate::texture::Environment>>,
}

impl DrawList {
    /// Gives tangent frames (MikkTSpace, [`crate::mesh::tangents`]) to the meshes whose
    /// material reads a tangent-space normal map through UV set 0 and that have none; each
    /// shared mesh is processed once. Returns notes on what was done.
    pub fn prepare_tangents(&mut self) -> Vec<String> {
        use crate::scene::material::NormalSpace;
        use crate::texture::TexCoordFn;
        let mut done: std::collections::HashMap<*const Mesh, Arc<Mesh>> = Default::default();
        let mut notes = Vec::new();
        for inst in &mut self.instances {
            let wants = inst.material.normal_map.as_ref().is_some_and(|nm| {
                nm.space == NormalSpace::Tangent && matches!(nm.texture.coords, TexCoordFn::Uv(0))
            });
            if !wants || inst.mesh.tangents.is_some() || inst.mesh.uvs.is_empty() {
                continue;
            }
            let key = Arc::as_ptr(&inst.mesh);
            let mesh = done.entry(key).or_insert_with(|| {
                let mut m = (*inst.mesh).clone();
                let split = crate::mesh::tangents::generate(&mut m, 0);
                if split > 0 {
                    notes.push(format!(
                        "mesh '{}': {split} vertices duplicated where MikkTSpace frames differ",
                        m.name
                    ));
                }
                Arc::new(m)
            });
            inst.mesh = mesh.clone();
        }
        notes
    }
}

/// Deeper hierarchies than this are refused (a guard against hostile files).
pub const MAX_NODE_DEPTH: usize = 1024;
/// A graph that expands to more node visits than this is refused: a node reached through many
/// paths (shared children, level after level) multiplies, like nested entity expansion in XML.
pub const MAX_NODE_VISITS: usize = 1 << 22;

impl Scene {
    /// Adds a node and returns its index.
    pub fn add_node(&mut self, node: Node) -> usize {
        self.nodes.push(node);
        self.nodes.len() - 1
    }

    /// Adds a node as a new root.
    pub fn add_root(&mut self, node: Node) -> usize {
        let i = self.add_node(node);
        self.roots.push(i);
        i
    }

    /// Walks the graph from the roots, composing transforms (world = parent_world · local), and
    /// collects instances, lights and cameras in world space. A node reached twice along one path
    /// (a cycle), an index out of range or a hierarchy deeper than [`MAX_NODE_DEPTH`] is an error.
    pub fn flatten(&self) -> Result<DrawList> {
        let mut out = DrawList::default();
        for (verts, c) in &self.polylines {
            out.lines.extend(verts.windows(2).map(|w| (w[0], w[1], *c)));
        }
        out.lines
            .extend(self.points.iter().map(|&(p, c)| (p, p, c)));
        let mut on_path = vec![false; self.nodes.len()];
        // Explicit stack: (node, parent world transform, depth, entering?).
        let mut stack: Vec<(usize, Mat4, usize, bool)> = self
            .roots
            .iter()
            .rev()
            .map(|&r| (r, Mat4::IDENTITY, 0, true))
            .collect();
        let mut visits = 0usize;
        while let Some((i, parent, depth, entering)) = stack.pop() {
            let node = self.nodes.get(i).ok_or_else(|| {
                Error::Parameter(format!(
                    "scene graph refers to node {i}, but there are only {} nodes",
                    self.nodes.len()
                ))
            })?;
            if !entering {
                on_path[i] = false;
                continue;
            }
            if on_path[i] {
                return Err(Error::Parameter(format!(
                    "scene graph has a cycle through node {i} ('{}')",
                    node.name
                )));
            }
            if depth > MAX_NODE_DEPTH {
                return Err(Error::Parameter(format!(
                    "scene graph is deeper than {MAX_NODE_DEPTH} levels at node {i}"
                )));
            }
            visits += 1;
            if visits > MAX_NODE_VISITS {
                return Err(Error::Parameter(format!(
                    "scene graph expands to more than {MAX_NODE_VISITS} node instances (nodes shared through many paths)"
                )));
            }
            on_path[i] = true;
            let world = parent * node.local;
            for p in &node.primitives {
                out.instances
                    .push(Instance::new(p.mesh.clone(), p.material.clone(), world));
            }
            if let Some(l) = &node.light {
                out.lights.push(l.transformed(&world));
            }
            if let Some(c) = &node.camera {
                out.cameras.push(PlacedCamera {
                    camera: c.clone(),
                    world_from_camera: world,
                });
            }
            stack.push((i, parent, depth, false));
            for &c in node.children.iter().rev() {
                stack.push((c, world, depth + 1, true));
            }
        }
        Ok(out)
    }
}

impl DrawList {
    /// Folds `add` over each point that frames the instances in world space: every vertex of
    /// a mesh drawn by at most four instances, and for a mesh drawn by more, the corners of its
    /// box (found once) under each instance's transform, conservative under rotation:
    /// transforming every vertex of every instance would cost instances × vertices. A mesh's
    /// vertices are folded in parallel runs from `empty`, joined by `merge`, so the fold must
    /// not depend on the order of the points (a box, a maximum).
    pub fn fold_framing_points<T: Clone + Send + Sync>(
        &self,
        empty: T,
        add: impl Fn(&mut T, Vec3) + Sync,
        merge: impl Fn(&mut T, T) + Sync,
    ) -> T {
        use rayon::prelude::*;
        let mut uses: std::collections::HashMap<*const Mesh, (usize, Aabb)> = Default::default();
        for inst in &self.instances {
            uses.entry(Arc::as_ptr(&inst.mesh))
                .or_insert((0, Aabb::EMPTY))
                .0 += 1;
        }
        let mut acc = empty.clone();
        for inst in &self.instances {
            let Some((n, local)) = uses.get_mut(&Arc::as_ptr(&inst.mesh)) else {
                continue;
            };
            if *n <= 4 {
                let part = inst
                    .mesh
                    .positions
                    .par_chunks(8192)
                    .map(|c| {
                        let mut a = empty.clone();
                        for &p in c {
                            add(&mut a, inst.model.transform_point3(p));
                        }
                        a
                    })
                    .reduce(
                        || empty.clone(),
                        |mut a, b| {
                            merge(&mut a, b);
                            a
                        },
                    );
                merge(&mut acc, part);
                continue;
            }
            if local.is_empty() {
                *local = inst.mesh.bounds();
            }
            if !local.is_empty() {
                let (lo, hi) = (local.min, local.max);
                for k in 0..8 {
                    let pick = |bit: usize, a: f32, b: f32| if k & bit == 0 { a } else { b };
                    let c = Vec3::new(
                        pick(1, lo.x, hi.x),
                        pick(2, lo.y, hi.y),
                        pick(4, lo.z, hi.z),
                    );
                    add(&mut acc, inst.model.transform_point3(c));
                }
            }
        }
        acc
    }

    /// World-space bounds of everything drawn (the instances' framing points and the lines).
    pub fn bounds(&self) -> Aabb {
        let mut b = self.fold_framing_points(Aabb::EMPTY, |b, p| b.grow(p), |b, o| b.grow_box(&o));
        for &(p, q, _) in &self.lines {
            if p.is_finite() && q.is_finite() {
                b.grow(p);
                b.grow(q);
            }
        }
        b
    }

    pub fn triangle_count(&self) -> usize {
        self.instances.iter().map(|i| i.mesh.triangle_count()).sum()
    }

    /// Appends another draw list (used to merge several models into one scene).
    pub fn extend(&mut self, other: DrawList) {
        self.instances.extend(other.instances);
        self.lights.extend(other.lights);
        self.cameras.extend(other.cameras);
        self.lines.extend(other.lines);
    }

    /// Applies a further transform to everything (placing a loaded model in a scene file).
    pub fn transform(&mut self, m: &Mat4) {
        for inst in &mut self.instances {
            inst.set_model(*m * inst.model);
        }
        for l in &mut self.lights {
            *l = l.transformed(m);
        }
        for c in &mut self.cameras {
            c.world_from_camera = *m * c.world_from_camera;
        }
        for (p, q, _) in &mut self.lines {
            (*p, *q) = (m.transform_point3(*p), m.transform_point3(*q));
        }
    }
}

/// The world position of a point given in a node's space, for tests and tools.
pub fn world_point(world: &Mat4, p: Vec3) -> Vec3 {
    world.transform_point3(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Quat;

    fn tri_mesh() -> Arc<Mesh> {
        Arc::new(Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            indices: vec![[0, 1, 2]],
            ..Default::default()
        })
    }

    #[test]
    fn node_transforms_compose_parent_first() {
        // glTF: a node's global transform is parent_global · local, local = T · R · S.
        let mut s = Scene::default();
        let leaf = s.add_node(Node {
            local: Mat4::from_scale_rotation_translation(
                Vec3::splat(2.0),
                Quat::IDENTITY,
                Vec3::new(0.0, 0.0, 1.0),
            ),
            primitives: vec![Primitive {
                mesh: tri_mesh(),
                material: Arc::new(Material::default()),
            }],
            ..Default::default()
        });
        let mid = s.add_node(Node {
            local: Mat4::from_rotation_y(std::f32::consts::FRAC_PI_2),
            children: vec![leaf],
            ..Default::default()
        });
        s.add_root(Node {
            local: Mat4::from_translation(Vec3::new(10.0, 0.0, 0.0)),
            children: vec![mid],
            ..Default::default()
        });
        let dl = s.flatten().unwrap();
        assert_eq!(dl.instances.len(), 1);
        // Object point (1,0,0): scale → (2,0,0), translate → (2,0,1), rotate 90° about Y →
        // (1,0,−2), translate → (11,0,−2).
        let p = dl.instances[0].model.transform_point3(Vec3::X);
        assert!((p - Vec3::new(11.0, 0.0, -2.0)).length() < 1e-5, "{p}");
    }

    #[test]
    fn cycles_are_errors_not_hangs() {
        let mut s = Scene::default();
        let a = s.add_node(Node::default());
        let b = s.add_node(Node {
            children: vec![a],
            ..Default::default()
        });
        s.nodes[a].children.push(b);
        s.roots.push(a);
        let e = s.flatten().unwrap_err().to_string();
        assert!(e.contains("cycle"), "{e}");
    }

    #[test]
    fn shared_subtrees_are_instanced_not_cycles() {
        // A DAG where one node is the child of two parents is legal (instancing).
        let mut s = Scene::default();
        let leaf = s.add_node(Node {
            primitives: vec![Primitive {
                mesh: tri_mesh(),
                material: Arc::new(Material::default()),
            }],
            ..Default::default()
        });
        for x in [1.0, 2.0] {
            s.add_root(Node {
                local: Mat4::from_translation(Vec3::new(x, 0.0, 0.0)),
                children: vec![leaf],
                ..Default::default()
            });
        }
        assert_eq!(s.flatten().unwrap().instances.len(), 2);
    }

    #[test]
    fn exponential_sharing_is_refused_not_expanded() {
        // Ten levels, each node naming the next ten times: 10^9 leaf paths.
        let mut s = Scene::default();
        let mut next = s.add_node(Node::default());
        for _ in 0..9 {
            next = s.add_node(Node {
                children: vec![next; 10],
                ..Default::default()
            });
        }
        s.roots.push(next);
        let e = s.flatten().unwrap_err().to_string();
        assert!(e.contains("node instances"), "{e}");
    }

    #[test]
    fn normal_matrix_keeps_normals_perpendicular_under_nonuniform_scale() {
        let mut s = Scene::default();
        s.add_root(Node {
            local: Mat4::from_scale(Vec3::new(4.0, 1.0, 1.0)),
            primitives: vec![Primitive {
                mesh: tri_mesh(),
                material: Arc::new(Material::default()),
            }],
            ..Default::default()
        });
        let inst = &s.flatten().unwrap().instances[0];
        // Surface x + y = 1 has normal (1,1,0); after scaling x by 4 the tangent (−1,1,0) becomes
        // (−4,1,0), and the transformed normal must stay perpendicular to it.
        let n = inst.normal_matrix * Vec3::new(1.0, 1.0, 0.0);
        let t = inst.model.transform_vector3(Vec3::new(-1.0, 1.0, 0.0));
        assert!(n.dot(t).abs() < 1e-5);
    }
}
