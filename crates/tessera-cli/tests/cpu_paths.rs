//! Every way this machine can run the texture lanes gives the same image: texels read by the
//! gather instruction (where the CPU has AVX2) and by scalar loads, chosen per process at
//! start-up or by `TESSERA_GATHER`, bit for bit in float output.

mod common;

use common::*;
use std::process::{Command, Output};

fn run(gather: &str, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(args)
        .env("TESSERA_GATHER", gather)
        .output()
        .expect("run tessera")
}

#[test]
fn gather_and_loads_render_the_same_images() {
    let d = scratch("cpu-paths");
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/bench/");
    // Each scene, its options and how many distinct values its image has at least (the
    // checkerboard's two colours with the nearest texel; many where texels are filtered).
    let cases: [(&str, &[&str], usize); 6] = [
        ("grazing_plane.toml", &["--filter", "nearest"], 2),
        ("grazing_plane.toml", &["--filter", "bilinear"], 100),
        ("grazing_plane.toml", &["--filter", "trilinear"], 100),
        ("grazing_plane.toml", &["--filter", "aniso"], 100),
        ("big_mesh.toml", &[], 100),
        ("shadowed.toml", &["--spp", "4"], 100),
    ];
    for (k, (scene, extra, least)) in cases.iter().enumerate() {
        let scene = format!("{root}{scene}");
        let images: Vec<Vec<u32>> = ["0", "1"]
            .iter()
            .map(|g| {
                let out = d.join(format!("{k}-{g}.exr"));
                let mut args = vec!["render", &scene, "--width", "240", "--height", "136", "-q"];
                args.extend_from_slice(extra);
                args.extend_from_slice(&["-o", out.to_str().unwrap()]);
                let o = run(g, &args);
                assert!(o.status.success(), "{scene} {extra:?}: {}", stderr(&o));
                let img = exr::prelude::read_first_flat_layer_from_file(&out).unwrap();
                let bits: Vec<u32> = img.layer_data.channel_data.list[0]
                    .sample_data
                    .values_as_f32()
                    .map(f32::to_bits)
                    .collect();
                bits
            })
            .collect();
        // A textured image, not a blank one, the same to the bit.
        let mut distinct = images[0].clone();
        distinct.sort_unstable();
        distinct.dedup();
        assert!(
            distinct.len() >= *least,
            "{scene} {extra:?}: {} values",
            distinct.len()
        );
        assert!(
            images[0] == images[1],
            "{scene} {extra:?}: loads and gather differ"
        );
    }
}

#[test]
fn bench_says_how_it_reads_texels() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/bench/grazing_plane.toml"
    );
    let avx2 = cfg!(all(target_arch = "x86_64", target_feature = "avx2"));
    for (env, want) in [("0", "loads"), ("1", if avx2 { "gather" } else { "loads" })] {
        let args = ["bench", scene, "--frames", "1", "--warmup", "0", "--json"];
        let o = run(env, &args);
        assert!(o.status.success(), "{}", stderr(&o));
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(j["texel_reads"], want, "TESSERA_GATHER={env}");
    }
}
