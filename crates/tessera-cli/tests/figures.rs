//! `tessera figure`: the list of the text's figures, every figure rendered (small), and the
//! gallery page in docs/ kept in step with the figure files.

mod common;

use common::{scratch, stderr, tessera};
use std::collections::HashSet;
use std::path::Path;

fn listed() -> Vec<(String, String)> {
    let o = tessera(&["figure", "list"]);
    assert!(o.status.success(), "{}", stderr(&o));
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter(|l| !l.contains("grazing-plane"))
        .map(|l| {
            let (number, title) = l.split_once("  ").expect("number, two spaces, title");
            (number.to_string(), title.trim().to_string())
        })
        .collect()
}

#[test]
fn the_list_names_at_least_25_figures_by_their_numbers() {
    let figures = listed();
    assert!(figures.len() >= 25, "{} figures", figures.len());
    let mut seen = HashSet::new();
    for (number, title) in &figures {
        let plain = number.trim_start_matches('§');
        let mut parts = plain.split('.');
        let chapter: u32 = parts.next().unwrap().parse().unwrap();
        assert!((10..=12).contains(&chapter), "{number}: chapters 10 to 12");
        assert!(
            parts.all(|p| p.chars().next().is_some_and(|c| c.is_ascii_digit())),
            "{number}"
        );
        assert!(!title.is_empty(), "{number} has a title");
        assert!(seen.insert(number.clone()), "{number} is listed twice");
    }
    // The text's order: chapter 10 first, chapter 12 last.
    assert!(figures.first().unwrap().0.starts_with("10."));
    assert!(figures.last().unwrap().0.starts_with("12."));
}

#[test]
fn every_figure_renders_and_the_gallery_page_has_them_all() {
    let d = scratch("figures");
    let md = d.join("figures.md");
    let o = tessera(&[
        "figure",
        "all",
        "--width",
        "120",
        "--height",
        "72",
        "-o",
        d.join("gallery").to_str().unwrap(),
        "--markdown",
        md.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let figures = listed();
    let pictures: Vec<_> = std::fs::read_dir(d.join("gallery"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(pictures.len(), figures.len());
    for p in &pictures {
        let img = image::open(p).unwrap().to_rgb8();
        assert_eq!((img.width(), img.height()), (120, 72), "{}", p.display());
        let colours: HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
        assert!(colours.len() > 1, "{} is flat", p.display());
    }
    // The page links each picture relative to itself and carries each caption.
    let page = std::fs::read_to_string(&md).unwrap();
    for (number, title) in &figures {
        assert!(
            page.contains(&format!("## {number} — {title}")),
            "{number} on the page"
        );
    }
    assert!(page.contains("](gallery/"), "links relative to the page");

    // docs/figures.md is this page, written for the repository's own gallery.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let docs = std::fs::read_to_string(root.join("docs/figures.md")).unwrap();
    for (number, title) in &figures {
        assert!(
            docs.contains(&format!("## {number} — {title}")),
            "docs/figures.md lacks {number}: run the command at its top"
        );
    }
    for line in docs.lines().filter(|l| l.starts_with("![")) {
        let link = line.split("](").nth(1).unwrap().trim_end_matches(')');
        assert!(
            root.join("docs").join(link).is_file(),
            "docs/figures.md links {link}, which is missing"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn one_figure_by_number_at_its_own_size_and_unknown_ones_refused() {
    let d = scratch("figure-one");
    let out = d.join("seam.png");
    let o = tessera(&[
        "figure",
        "11.17",
        "-o",
        out.to_str().unwrap(),
        "--scale",
        "0.25",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("§11.2.5"), "the caption is printed");
    let img = image::open(&out).unwrap();
    assert_eq!(
        (img.width(), img.height()),
        (200, 100),
        "the figure's 800×400, scaled"
    );
    let o = tessera(&["figure", "99.9"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "an unknown figure is a usage error"
    );
    assert!(stderr(&o).contains("figure list"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&d);
}
