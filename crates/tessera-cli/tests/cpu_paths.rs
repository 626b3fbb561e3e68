//! Every way this machine can run the hot loops gives the same image, bit for bit in float
//! output: each instruction set it runs (`TESSERA_ISA`: the build's baseline, and AVX-512
//! where the CPU has it) with texels read by the gather instruction (where the CPU has AVX2)
//! and by scalar loads (`TESSERA_GATHER`), both otherwise chosen per process at start-up.

mod common;

use common::*;
use std::process::{Command, Output};

fn run(isa: &str, gather: &str, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(args)
        .env("TESSERA_ISA", isa)
        .env("TESSERA_GATHER", gather)
        .output()
        .expect("run tessera")
}

/// Every (instruction set, texel reads) this CPU runs.
fn paths() -> Vec<(&'static str, &'static str)> {
    let isas = tessera::isa::supported();
    isas.iter()
        .flat_map(|i| [(i.name(), "0"), (i.name(), "1")])
        .collect()
}

#[test]
fn every_path_renders_the_same_images() {
    let paths = paths();
    eprintln!("paths on this CPU: {paths:?}");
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
        let images: Vec<Vec<u32>> = paths
            .iter()
            .map(|&(isa, g)| {
                let out = d.join(format!("{k}-{isa}-{g}.exr"));
                let mut args = vec!["render", &scene, "--width", "240", "--height", "136", "-q"];
                args.extend_from_slice(extra);
                args.extend_from_slice(&["-o", out.to_str().unwrap()]);
                let o = run(isa, g, &args);
                assert!(
                    o.status.success(),
                    "{scene} {extra:?} {isa}: {}",
                    stderr(&o)
                );
                let img = exr::prelude::read_first_flat_layer_from_file(&out).unwrap();
                // Every channel's values, one channel after another.
                let bits: Vec<u32> = (img.layer_data.channel_data.list.iter())
                    .flat_map(|c| c.sample_data.values_as_f32().map(f32::to_bits))
                    .collect();
                assert!(bits.len() >= 3 * 240 * 136, "{scene}: R, G and B");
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
        for (p, img) in paths.iter().zip(&images).skip(1) {
            assert!(
                *img == images[0],
                "{scene} {extra:?}: {p:?} differs from {:?}",
                paths[0]
            );
        }
    }
}

#[test]
fn bench_says_which_path_ran() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenes/bench/grazing_plane.toml"
    );
    let avx2 = cfg!(all(target_arch = "x86_64", target_feature = "avx2"));
    for isa in tessera::isa::supported().iter().map(|i| i.name()) {
        for (env, want) in [("0", "loads"), ("1", if avx2 { "gather" } else { "loads" })] {
            let args = ["bench", scene, "--frames", "1", "--warmup", "0", "--json"];
            let o = run(isa, env, &args);
            assert!(o.status.success(), "{}", stderr(&o));
            let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            assert_eq!(j["texel_reads"], want, "TESSERA_GATHER={env}");
            assert_eq!(j["isa"], isa);
        }
    }
}

#[test]
fn an_unknown_or_unsupported_instruction_set_is_a_usage_error() {
    let o = run("sse9", "0", &["render", "-o", "unused.png"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("unknown instruction set 'sse9'"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("baseline or avx512"), "{}", stderr(&o));
    if !tessera::isa::supports(tessera::isa::Isa::Avx512) {
        let o = run("avx512", "0", &["render", "-o", "unused.png"]);
        assert_eq!(o.status.code(), Some(2));
        assert!(stderr(&o).contains("cannot run avx512"), "{}", stderr(&o));
    }
}
