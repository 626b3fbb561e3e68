//! `tessera check` and `tessera repair`: a mesh's topology reported (§12.1.1), drawn, and repaired.

use crate::Ctx;
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::{Path, PathBuf};
use tessera::io::Limits;
use tessera::output::{Clobber, ColorSpace};

#[derive(Args)]
pub(crate) struct CheckArgs {
    /// A model file (.gltf, .glb, .obj, .ply, .off, .stl); all its meshes are checked as one.
    mesh: PathBuf,
    /// Treat vertices with exactly equal positions (−0 = +0) as one vertex [default for STL,
    /// which stores no shared vertices: every facet has its own three, so without welding
    /// no two facets would share an edge].
    #[arg(long, conflicts_with = "no_weld")]
    weld: bool,
    /// Check the file's own vertices, also for STL.
    #[arg(long)]
    no_weld: bool,
    /// Print one JSON object instead of words.
    #[arg(long)]
    json: bool,
    /// Also draw the mesh with its problems highlighted: boundary edges red, non-manifold
    /// edges magenta, non-manifold vertices yellow, inconsistently oriented faces orange,
    /// faces of self-intersecting pairs cyan; a legend of colour swatches with their counts
    /// (self-intersections as pairs) at the top left (in that order).
    #[arg(long, value_name = "PNG")]
    pub(crate) render: Option<PathBuf>,
}

#[derive(Args)]
pub(crate) struct RepairArgs {
    /// A model file; all its meshes are repaired and written as one.
    mesh: PathBuf,
    /// Output mesh (.obj or .ply), written atomically. OBJ keeps texture coordinates,
    /// normals, vertex colours, one group per mesh and their materials (an MTL beside it,
    /// named after it); PLY keeps the vertex attributes but not materials.
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    /// Treat vertices with exactly equal positions as one for topology (attributes stay per
    /// vertex, so UV seams and hard edges survive) [default for STL].
    #[arg(long, conflicts_with = "no_weld")]
    weld: bool,
    /// Use the file's own vertices, also for STL.
    #[arg(long)]
    no_weld: bool,
    /// Also split non-manifold vertices: each extra fan gets its own copy of the vertex.
    #[arg(long)]
    split_nonmanifold: bool,
    /// Close holes: each boundary loop is triangulated in its plane (ear clipping), with
    /// flat normals on the new triangles.
    #[arg(long)]
    fill_holes: bool,
    /// With --fill-holes, leave loops of more than N edges open (an open surface's outer
    /// rim, say).
    #[arg(long, value_name = "N", requires = "fill_holes", value_parser = clap::value_parser!(u32).range(3..))]
    max_hole_edges: Option<u32>,
}

/// Bytes per triangle `check` and `repair` take for a model read as one mesh: the mesh, its
/// edge tables, the self-intersection search (peak resident memory for a 1,000,000-triangle
/// torus: about 150 MB checked, 255 MB repaired).
const WHOLE_MESH_BYTES_PER_TRIANGLE: u64 = 256;

/// Refuses a model whose meshes, each drawn by every instance, would pass the memory budget as
/// one mesh (fifty thousand instances of a 20,000-triangle mesh are a billion triangles).
fn check_whole_mesh_budget(
    dl: &tessera::scene::DrawList,
    path: &Path,
    limits: &Limits,
) -> Result<()> {
    let triangles: u64 = dl
        .instances
        .iter()
        .map(|i| i.mesh.indices.len() as u64)
        .sum();
    let need = triangles.saturating_mul(WHOLE_MESH_BYTES_PER_TRIANGLE);
    if need > limits.max_memory {
        bail!(
            "{}: its {} instances make {triangles} triangles, about {} MiB to check as one mesh, more than the memory budget of {} MiB (raise it with --max-memory)",
            path.display(),
            dl.instances.len(),
            need >> 20,
            limits.max_memory >> 20
        );
    }
    Ok(())
}

/// A file's own vertices: no normals made for meshes without them (making them would split
/// vertices at creases, and cut the mesh apart along them).
fn own_vertices(limits: &Limits) -> Limits {
    Limits {
        make_normals: false,
        ..*limits
    }
}

/// What a model holds besides its triangles: polylines and points (OBJ `l` and `p`).
struct NotFaces {
    lines: usize,
    points: usize,
}

/// [`whole_mesh_with_attributes`], and the bytes the model's meshes (with their attributes) take as indexed
/// meshes and as separate triangles (§12.1.2).
fn whole_mesh_and_memory(
    path: &Path,
    limits: &Limits,
) -> Result<(tessera::mesh::Mesh, usize, usize, NotFaces)> {
    let loaded = tessera::io::load_model(path, &own_vertices(limits))?;
    let other = NotFaces {
        lines: loaded.scene.polylines.len(),
        points: loaded.scene.points.len(),
    };
    let dl = loaded.scene.flatten()?;
    check_whole_mesh_budget(&dl, path, limits)?;
    let indexed: usize = dl.instances.iter().map(|i| i.mesh.memory_bytes()).sum();
    let separate: usize = dl
        .instances
        .iter()
        .map(|i| i.mesh.separate_memory_bytes())
        .sum();
    // One instance in place (the usual PLY, STL or OBJ): its mesh as it is, not a copy.
    let mut dl = dl;
    if dl.instances.len() == 1 && dl.instances[0].model == tessera::math::Mat4::IDENTITY {
        if let Some(inst) = dl.instances.pop() {
            drop(loaded);
            let m = std::sync::Arc::try_unwrap(inst.mesh).unwrap_or_else(|a| (*a).clone());
            let all = tessera::mesh::Mesh {
                positions: m.positions,
                indices: m.indices,
                ..Default::default()
            };
            return Ok((all, indexed, separate, other));
        }
    }
    let mut all = tessera::mesh::Mesh::default();
    for inst in &dl.instances {
        let base = all.positions.len() as u32;
        all.positions.extend(
            inst.mesh
                .positions
                .iter()
                .map(|&p| inst.model.transform_point3(p)),
        );
        all.indices
            .extend(inst.mesh.indices.iter().map(|t| t.map(|i| i + base)));
    }
    Ok((all, indexed, separate, other))
}

/// A model as one mesh with its groups (see [`whole_mesh_with_attributes`]).
struct Whole {
    mesh: tessera::mesh::Mesh,
    face_groups: Vec<u32>,
    groups: Vec<tessera::io::write::Group>,
    notes: Vec<String>,
}

/// All of a model's meshes in world space as one, with their attributes (normals turned by
/// each instance's normal matrix; texture coordinate sets that every mesh has; vertex colours,
/// white where a mesh has none), a group per instance with its material, each triangle's
/// group, and notes on what could not be kept.
fn whole_mesh_with_attributes(path: &Path, limits: &Limits) -> Result<Whole> {
    use tessera::math::Vec4;
    let loaded = tessera::io::load_model(path, &own_vertices(limits))?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let dl = loaded.scene.flatten()?;
    check_whole_mesh_budget(&dl, path, limits)?;
    let mut notes = Vec::new();
    let sets = dl
        .instances
        .iter()
        .map(|i| i.mesh.uvs.len())
        .min()
        .unwrap_or(0);
    if dl.instances.iter().any(|i| i.mesh.uvs.len() > sets) {
        notes.push(format!(
            "texture coordinate sets beyond the {sets} every mesh has are not kept"
        ));
    }
    let colours = dl.instances.iter().any(|i| i.mesh.colors.is_some());
    if dl.instances.iter().any(|i| i.mesh.tangents.is_some()) {
        notes.push("tangents are not kept (they are made again from the UVs when needed)".into());
    }
    let mut all = tessera::mesh::Mesh {
        name: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        normals: Some(Vec::new()),
        uvs: vec![Vec::new(); sets],
        colors: colours.then(Vec::new),
        ..Default::default()
    };
    let mut face_groups = Vec::new();
    let mut groups: Vec<tessera::io::write::Group> = Vec::new();
    for (k, inst) in dl.instances.iter().enumerate() {
        let mut mesh = (*inst.mesh).clone();
        mesh.ensure_normals();
        let base = all.positions.len() as u32;
        all.positions.extend(
            mesh.positions
                .iter()
                .map(|&p| inst.model.transform_point3(p)),
        );
        if let (Some(out), Some(n)) = (&mut all.normals, &mesh.normals) {
            out.extend(
                n.iter()
                    .map(|&v| (inst.normal_matrix * v).try_normalize().unwrap_or(v)),
            );
        }
        for (out, set) in all.uvs.iter_mut().zip(&mesh.uvs) {
            out.extend_from_slice(set);
        }
        if let Some(out) = &mut all.colors {
            match &mesh.colors {
                Some(c) => out.extend_from_slice(c),
                None => out.extend(std::iter::repeat_n(Vec4::ONE, mesh.positions.len())),
            }
        }
        // A mirroring transform turns the winding: swap it back so the fronts stay fronts.
        let mirrored = inst.model.determinant() < 0.0;
        all.indices.extend(mesh.indices.iter().map(|t| {
            let t = t.map(|i| i + base);
            if mirrored {
                [t[0], t[2], t[1]]
            } else {
                t
            }
        }));
        face_groups.extend(std::iter::repeat_n(k as u32, mesh.indices.len()));
        let default = inst.material.name == "default";
        groups.push(tessera::io::write::Group {
            name: if mesh.name.is_empty() {
                format!("part{k}")
            } else {
                mesh.name.clone()
            },
            material: (!default).then(|| inst.material.clone()),
        });
    }
    Ok(Whole {
        mesh: all,
        face_groups,
        groups,
        notes,
    })
}

/// `tessera check`: the mesh's topology, self-intersections, memory and area, as a report or
/// as JSON.
pub(crate) fn check(args: CheckArgs, ctx: &Ctx) -> Result<()> {
    let (all, indexed, separate, other) = whole_mesh_and_memory(&args.mesh, &ctx.limits)?;
    // STL shares no vertices: its topology means something only welded.
    let unindexed = args
        .mesh
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("stl"));
    let weld = args.weld || (unindexed && !args.no_weld);
    let (r, crossing) = tessera::mesh::check(&all, weld)?;
    if let Some(out) = &args.render {
        render_problems(&all, weld, &crossing, out, ctx.clobber)?;
    }
    if args.json {
        let mut j = serde_json::to_value(&r)?;
        j["path"] = args.mesh.display().to_string().into();
        j["welded"] = weld.into();
        j["self_intersections"] = crossing.len().into();
        j["memory_indexed_bytes"] = indexed.into();
        j["memory_separate_bytes"] = separate.into();
        j["surface_area"] = all.surface_area().into();
        j["lines"] = other.lines.into();
        j["points"] = other.points.into();
        println!("{}", serde_json::to_string_pretty(&j)?);
        return Ok(());
    }
    let yn = |b: bool| if b { "yes" } else { "no" };
    let opt = |x: Option<i64>| {
        x.map(|v| v.to_string())
            .unwrap_or_else(|| "not defined".into())
    };
    let how = match (weld, args.weld) {
        (true, true) => " (welded)",
        (true, false) => {
            " (welded: STL stores no shared vertices; --no-weld checks the file's own)"
        }
        (false, _) if unindexed => {
            " (not welded: no two facets share a vertex, so every edge is a boundary)"
        }
        (false, _) => "",
    };
    println!("{}{how}", args.mesh.display());
    println!(
        "  vertices {}, faces {}, edges {}, surface area {}",
        r.vertices,
        r.faces,
        r.edges,
        all.surface_area()
    );
    if other.lines + other.points > 0 {
        println!(
            "  lines {}, points {} (not faces: left out of the report below)",
            other.lines, other.points
        );
    }
    println!(
        "  boundary edges {}, non-manifold edges {}, non-manifold vertices {}",
        r.boundary_edges, r.nonmanifold_edges, r.nonmanifold_vertices
    );
    println!(
        "  degenerate faces {} (dropped), zero-area faces {}, duplicate faces {}",
        r.degenerate_faces, r.zero_area_faces, r.duplicate_faces
    );
    println!(
        "  components {}, boundary loops {}, Euler characteristic {}, genus {}",
        r.components,
        opt(r.boundary_loops.map(|x| x as i64)),
        r.euler_characteristic,
        opt(r.genus)
    );
    println!(
        "  self-intersections {} (pairs of triangles that meet without sharing a corner)",
        crossing.len()
    );
    println!(
        "  watertight {}, manifold {}, manifold with boundary {}, consistently oriented {}, orientable {}",
        yn(r.is_watertight), yn(r.is_manifold), yn(r.is_manifold_with_boundary), yn(r.is_consistently_oriented), yn(r.is_orientable)
    );
    println!(
        "  storage as loaded (positions and attributes): indexed {indexed} bytes, separate triangles {separate} bytes"
    );
    Ok(())
}

pub(crate) fn repair(args: RepairArgs, ctx: &Ctx) -> Result<()> {
    let Whole {
        mesh: all,
        face_groups,
        groups,
        mut notes,
    } = whole_mesh_with_attributes(&args.mesh, &ctx.limits)?;
    let unindexed = args
        .mesh
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("stl"));
    let options = tessera::mesh::repair::RepairOptions {
        weld: args.weld || (unindexed && !args.no_weld),
        split_nonmanifold: args.split_nonmanifold,
        fill_holes: args.fill_holes,
        max_hole_edges: args.max_hole_edges.map(|n| n as usize),
    };
    let fixed = tessera::mesh::repair::repair_with(&all, Some(&face_groups), &options);
    let r = fixed.report;
    // Nothing is written that `check` would refuse to read.
    if fixed.mesh.indices.is_empty() {
        bail!(
            "{}: nothing to write: no triangle is left after repair ({} degenerate, {} duplicate removed); {} not written",
            args.mesh.display(),
            r.degenerate_removed,
            r.duplicates_removed,
            args.output.display()
        );
    }
    if let Err(p) = fixed.mesh.validate() {
        bail!(
            "{}: the repaired mesh is not valid ({p}; a transform that overflows makes non-finite positions); {} not written",
            args.mesh.display(),
            args.output.display()
        );
    }
    let ply = args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ply"));
    if ply && groups.iter().any(|g| g.material.is_some()) {
        notes.push("PLY keeps no materials: write .obj to keep them".into());
    }
    let file = tessera::io::write::MeshFile {
        mesh: &fixed.mesh,
        position_of: Some(&fixed.position_of),
        groups: &groups,
        face_groups: &fixed.face_groups,
    };
    let written = tessera::io::write::write_mesh_file(&file, &args.output, ctx.clobber)?;
    let mut said = format!(
        "merged {} vertices, removed {} degenerate and {} duplicate triangles and {} unused positions, split {} non-manifold vertex fans, flipped {} for consistency and {} outward, turned {} normals; {} components not orientable",
        r.vertices_merged, r.degenerate_removed, r.duplicates_removed, r.unused_removed, r.vertices_split, r.flipped_for_consistency, r.flipped_outward, r.normals_flipped, r.non_orientable_components
    );
    if args.fill_holes {
        let _ = std::fmt::Write::write_fmt(
            &mut said,
            format_args!(
                "; filled {} holes with {} triangles, left {} open",
                r.holes_filled, r.hole_triangles, r.holes_left
            ),
        );
    }
    println!("{said}");
    for n in &notes {
        eprintln!("note: {n}");
    }
    let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    eprintln!("wrote {}", names.join(", "));
    Ok(())
}

fn render_problems(
    mesh: &tessera::mesh::Mesh,
    weld: bool,
    crossing: &[[u32; 2]],
    out: &Path,
    clobber: Clobber,
) -> Result<()> {
    tessera::output::Format::from_path(out)?;
    let (frame, counts) = problems_frame(mesh, weld, crossing, 960, 720)?;
    tessera::output::write_frame_with(&frame, out, ColorSpace::Srgb, clobber)
        .context("cannot write")?;
    eprintln!(
        "wrote {}: boundary edges (red) {}, non-manifold edges (magenta) {}, non-manifold vertices (yellow) {}, inconsistently oriented faces (orange) {}, self-intersecting pairs (cyan faces) {}",
        out.display(), counts[0], counts[1], counts[2], counts[3], counts[4]
    );
    Ok(())
}

/// `check --weld --render`'s picture of a model file, for figures: the topology of its
/// positions.
pub(crate) fn problems_picture(
    path: &Path,
    ctx: &Ctx,
    width: u32,
    height: u32,
) -> Result<tessera::render::Frame> {
    let (all, _, _, _) = whole_mesh_and_memory(path, &ctx.limits)?;
    let weld = true;
    let crossing = tessera::mesh::intersect::self_intersections(&all)?;
    Ok(problems_frame(&all, weld, &crossing, width, height)?.0)
}

/// The mesh drawn with its problems marked (boundary edges red, non-manifold edges magenta,
/// non-manifold vertices yellow, inconsistently oriented faces orange, self-intersecting
/// faces cyan) and a legend of their counts, which are returned too.
fn problems_frame(
    mesh: &tessera::mesh::Mesh,
    weld: bool,
    crossing: &[[u32; 2]],
    width: u32,
    height: u32,
) -> Result<(tessera::render::Frame, [usize; 5])> {
    use std::sync::Arc;
    use tessera::math::{Mat4, Vec3};
    use tessera::scene::{DrawList, Instance, Material, ShadingModel};
    let p = tessera::mesh::topology::problems(mesh, weld);
    let bad: std::collections::HashSet<usize> = p.inconsistent_faces.iter().copied().collect();
    let meeting: std::collections::HashSet<usize> =
        crossing.iter().flatten().map(|&k| k as usize).collect();
    // Faces of each kind: 0 plain, 1 inconsistently oriented, 2 self-intersecting (which
    // wins over orientation).
    let kind = |k: usize| {
        if meeting.contains(&k) {
            2
        } else if bad.contains(&k) {
            1
        } else {
            0
        }
    };
    let part = |want: u8| tessera::mesh::Mesh {
        positions: mesh.positions.clone(),
        indices: mesh
            .indices
            .iter()
            .enumerate()
            .filter(|(k, _)| kind(*k) == want)
            .map(|(_, t)| *t)
            .collect(),
        ..Default::default()
    };
    let mat = |c: Vec3| {
        Arc::new(Material {
            model: ShadingModel::Lambert,
            base_color: c.extend(1.0),
            lines: false,
            ..Default::default()
        })
    };
    let (red, magenta, yellow, orange, cyan) = (
        Vec3::new(0.9, 0.05, 0.05),
        Vec3::new(0.8, 0.0, 0.8),
        Vec3::new(1.0, 0.85, 0.0),
        Vec3::new(1.0, 0.45, 0.05),
        Vec3::new(0.0, 0.7, 0.85),
    );
    let mut dl = DrawList::default();
    for (m, c) in [
        (part(0), Vec3::splat(0.7)),
        (part(1), orange),
        (part(2), cyan),
    ] {
        if !m.indices.is_empty() {
            let mut m = m;
            m.ensure_normals();
            dl.instances
                .push(Instance::new(Arc::new(m), mat(c), Mat4::IDENTITY));
        }
    }
    if dl.instances.is_empty() {
        bail!("the mesh has no faces to draw");
    }
    let size = dl.bounds().radius().max(1e-6) * 0.012;
    dl.lines
        .extend(p.boundary_edges.iter().map(|&(a, b)| (a, b, red)));
    dl.lines
        .extend(p.nonmanifold_edges.iter().map(|&(a, b)| (a, b, magenta)));
    for &v in &p.nonmanifold_vertices {
        for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
            dl.lines.push((v - axis * size, v + axis * size, yellow));
        }
    }
    let mut s = tessera::render::RenderSettings {
        width,
        height,
        spp: 4,
        background: Vec3::splat(0.95),
        ..Default::default()
    };
    s.lines.width = 2.5;
    let cam = tessera::io::scene::auto_camera(&dl, s.width as f32 / s.height as f32);
    dl.lights = tessera::io::scene::default_lights(&cam);
    let (mut frame, _) = tessera::render::render(&dl, &cam, &s, None)?;
    // Legend: swatch and count per problem kind.
    let counts = [
        p.boundary_edges.len(),
        p.nonmanifold_edges.len(),
        p.nonmanifold_vertices.len(),
        p.inconsistent_faces.len(),
        crossing.len(),
    ];
    for (k, (&c, n)) in [red, magenta, yellow, orange, cyan]
        .iter()
        .zip(counts)
        .enumerate()
    {
        let y = 12 + k as u32 * 26;
        tessera::figures::fill_rect(&mut frame, 12, y, 20, 20, c);
        tessera::figures::draw_number(&mut frame, 42, y + 2, n, 3, Vec3::splat(0.1));
    }
    Ok((frame, counts))
}
