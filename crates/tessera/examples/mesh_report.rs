//! A mesh report (§12.1): load a model, weld it, and print its topology (manifoldness,
//! orientation, boundary loops, Euler characteristic and genus) and the one-ring of its
//! first vertex walked on the half-edge structure.
//!
//! `cargo run --release -p tessera --example mesh_report -- model.obj` (without a file: a
//! generated Möbius band)

use tessera::mesh::halfedge::HalfEdgeMesh;
use tessera::mesh::topology;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mesh = match std::env::args().nth(1) {
        Some(path) => {
            let loaded = tessera::io::load_model(path.as_ref(), &tessera::io::Limits::default())?;
            let draw = loaded.scene.flatten()?;
            let first = draw.instances.first().ok_or("the file has no mesh")?;
            (*first.mesh).clone()
        }
        None => tessera::mesh::generate::mobius(1.0, 0.4, 48),
    };
    let (welded, merged) = tessera::mesh::weld::weld_positions(&mesh, 1e-6);
    let r = topology::report(&welded, false);
    println!(
        "vertices {} (welded {merged}), faces {}, edges {}",
        r.vertices, r.faces, r.edges
    );
    println!(
        "boundary edges {}, non-manifold edges {}, non-manifold vertices {}",
        r.boundary_edges, r.nonmanifold_edges, r.nonmanifold_vertices
    );
    println!(
        "manifold {}, with boundary {}, consistently oriented {}, orientable {}",
        r.is_manifold, r.is_manifold_with_boundary, r.is_consistently_oriented, r.is_orientable
    );
    println!(
        "components {}, boundary loops {:?}, Euler characteristic {}, genus {:?}",
        r.components, r.boundary_loops, r.euler_characteristic, r.genus
    );
    if r.is_manifold_with_boundary {
        let he = HalfEdgeMesh::new(&welded);
        let (ring, faces) = he.one_ring(0);
        println!("vertex 0: neighbours {ring:?}, faces {faces:?}");
    }
    Ok(())
}
