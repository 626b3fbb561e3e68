//! Topology benchmark: a generated 1,000,000-triangle mesh (a UV sphere of 1000 × 501 quads,
//! vertices duplicated along the seam and at the poles as the generator makes them), timed for
//! the half-edge build and the full `tessera check --weld` report.
//!
//! `cargo bench -p tessera --bench topology` (optionally `-- RUNS`). Medians over the runs; the
//! peak resident memory of the process is read from /proc/self/status. Compare with trimesh on
//! the same mesh with `scripts/bench_topology_trimesh.py`.

use std::time::Instant;
use tessera::mesh::{generate, halfedge::HalfEdgeMesh, topology, weld};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map(|kib| kib / 1024.0)
        .unwrap_or(f64::NAN)
}

fn main() {
    let runs: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(5);
    let mesh = generate::uv_sphere(1.0, 1000, 501);
    let rss0 = peak_rss_mib();
    println!(
        "mesh: {} triangles, {} vertices; peak RSS after generating {rss0:.0} MiB",
        mesh.indices.len(),
        mesh.positions.len()
    );
    let (mut t_report, mut t_weld, mut t_he) = (Vec::new(), Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..runs {
        let t = Instant::now();
        let r = topology::report(&mesh, true);
        t_report.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        let (w, _) = weld::weld_positions(&mesh, 0.0);
        t_weld.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        let he = HalfEdgeMesh::new(&w);
        t_he.push(t.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(&he);
        last = Some(r);
    }
    let r = last.expect("ran");
    println!(
        "report (welded): V {} E {} F {} χ {} genus {:?} manifold {}",
        r.vertices, r.edges, r.faces, r.euler_characteristic, r.genus, r.is_manifold
    );
    println!("full report (--weld) median {:.1} ms", median(t_report));
    println!("exact weld       median {:.1} ms", median(t_weld));
    println!("half-edge build  median {:.1} ms", median(t_he));
    println!("peak RSS {:.0} MiB", peak_rss_mib());
}
