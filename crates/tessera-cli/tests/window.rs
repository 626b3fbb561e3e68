//! `tessera view` in a real window, under Xvfb: it opens and renders, the picture on screen is
//! the one `p` saves, a mouse drag turns the view, keys change the settings, the view printed
//! by `c` renders the same picture with `tessera render`, and `q` closes it.
//!
//! Needs Debian's xvfb, xdotool and x11-apps (for xwd), which `scripts/test` installs. Where
//! they are missing the test says so and passes, except under CI (`CI` set), where it fails.

mod common;

use common::{scratch, tessera};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const WAIT: Duration = Duration::from_secs(60);

fn on_path(tool: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(tool).is_file()))
}

/// A virtual X server for the test's lifetime.
struct Xvfb {
    child: Child,
    display: String,
    log: PathBuf,
}

impl Xvfb {
    /// Starts a server whose messages go to `dir/xvfb.txt`, and waits until it answers.
    fn start(dir: &Path) -> Xvfb {
        // The server picks a free display itself and writes its number once it listens
        // (-displayfd), so servers of other runs, or the lock files of killed ones, are no
        // obstacle. Without -noreset the server resets whenever its last client leaves (each
        // xdotool call is one), and a client connecting during a reset may be turned away.
        let log = dir.join("xvfb.txt");
        let mut child = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "640x480x24",
                "-nolisten",
                "tcp",
                "-noreset",
            ])
            .stdout(Stdio::piped())
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .expect("start Xvfb");
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = mpsc::channel::<String>();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = BufReader::new(stdout).read_line(&mut line);
            let _ = tx.send(line);
        });
        let n = rx
            .recv_timeout(WAIT)
            .expect("Xvfb did not report its display");
        let display = format!(":{}", n.trim());
        let x = Xvfb {
            child,
            display,
            log,
        };
        assert!(x.display.len() > 1, "Xvfb did not start: {}", x.said());
        let t = Instant::now();
        while !x.run("xdotool", &["getdisplaygeometry"]).status.success() {
            assert!(
                t.elapsed() < WAIT,
                "Xvfb on {} does not answer: {}",
                x.display,
                x.said()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        x
    }

    /// What the server has written to stderr so far.
    fn said(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    fn run(&self, tool: &str, args: &[&str]) -> std::process::Output {
        Command::new(tool)
            .args(args)
            .env("DISPLAY", &self.display)
            .output()
            .unwrap_or_else(|e| panic!("run {tool}: {e}"))
    }

    fn xdotool(&self, args: &[&str]) -> String {
        let o = self.run("xdotool", args);
        assert!(o.status.success(), "xdotool {args:?}: {:?}", o);
        String::from_utf8_lossy(&o.stdout).trim().to_string()
    }

    /// The window's pixels as RGB rows, from `xwd` (X Window Dump: a big-endian header, a
    /// colour map, then the image in the server's byte order).
    fn screenshot(&self, window: &str) -> (usize, usize, Vec<[u8; 3]>) {
        let o = self.run("xwd", &["-id", window, "-silent"]);
        assert!(o.status.success(), "xwd: {o:?}");
        let d = o.stdout;
        let field = |i: usize| u32::from_be_bytes(d[4 * i..4 * i + 4].try_into().unwrap());
        let (header, width, height) = (field(0) as usize, field(4) as usize, field(5) as usize);
        let (byte_order, bpp, stride) = (field(7), field(11), field(12) as usize);
        let masks = [field(14), field(15), field(16)];
        let colors = field(19) as usize;
        assert_eq!(bpp, 32, "a 24-bit TrueColor screen has 32-bit pixels");
        let start = header + 12 * colors;
        let mut px = Vec::with_capacity(width * height);
        for y in 0..height {
            for x in 0..width {
                let at = start + y * stride + 4 * x;
                let b: [u8; 4] = d[at..at + 4].try_into().unwrap();
                let v = if byte_order == 0 {
                    u32::from_le_bytes(b)
                } else {
                    u32::from_be_bytes(b)
                };
                px.push(masks.map(|m| ((v & m) >> m.trailing_zeros()) as u8));
            }
        }
        (width, height, px)
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        // SIGTERM, so the server removes its lock file and socket (SIGKILL leaves them).
        let term = Command::new("kill")
            .arg(self.child.id().to_string())
            .status();
        if !term.is_ok_and(|s| s.success()) {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

fn png(path: &Path) -> (usize, usize, Vec<[u8; 3]>) {
    let im = image::open(path).unwrap().to_rgb8();
    let (w, h) = (im.width() as usize, im.height() as usize);
    (w, h, im.pixels().map(|p| p.0).collect())
}

/// The share of pixels that differ, and the largest difference of a channel.
fn differ(a: &[[u8; 3]], b: &[[u8; 3]]) -> (f64, u8) {
    assert_eq!(a.len(), b.len());
    let mut n = 0;
    let mut max = 0;
    for (p, q) in a.iter().zip(b) {
        let d = (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap();
        n += usize::from(d > 0);
        max = max.max(d);
    }
    (n as f64 / a.len() as f64, max)
}

/// A running `tessera view` in an Xvfb window.
struct Viewer {
    child: Child,
    window: String,
    log: PathBuf,
    printed: mpsc::Receiver<String>,
}

impl Viewer {
    /// Starts `tessera view ARGS` and waits for its window; the pointer goes into it (with no
    /// window manager, keys go to the window under the pointer). A viewer that could not open
    /// its display is started once more, since that is the X server's doing, not the viewer's
    /// (the server's own log goes into the message if it fails again).
    fn start(x: &Xvfb, dir: &Path, args: &[&str]) -> Viewer {
        match Viewer::try_start(x, dir, args) {
            Ok(v) => v,
            Err(said) if said.contains("cannot open a window") => {
                eprintln!("the viewer could not open the display; once more: {said}");
                Viewer::try_start(x, dir, args).unwrap_or_else(|said| {
                    panic!(
                        "no window; the viewer said: {said}; Xvfb said: {}",
                        x.said()
                    )
                })
            }
            Err(said) => panic!(
                "no window; the viewer said: {said}; Xvfb said: {}",
                x.said()
            ),
        }
    }

    /// Starts the viewer and waits for its window, or for it to end (its stderr then).
    fn try_start(x: &Xvfb, dir: &Path, args: &[&str]) -> Result<Viewer, String> {
        let log = dir.join("stderr.txt");
        let mut child = Command::new(env!("CARGO_BIN_EXE_tessera"))
            .arg("view")
            .args(args)
            .env("DISPLAY", &x.display)
            .stdout(Stdio::piped())
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .expect("start tessera view");
        let (tx, printed) = mpsc::channel::<String>();
        let stdout = child.stdout.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                let _ = tx.send(line);
            }
        });
        let t = Instant::now();
        let window = loop {
            let o = x.run("xdotool", &["search", "--name", "tessera view"]);
            let id = String::from_utf8_lossy(&o.stdout).trim().to_string();
            if let Some(first) = id.lines().next() {
                break first.to_string();
            }
            let said = || std::fs::read_to_string(&log).unwrap_or_default();
            if let Some(status) = child.try_wait().unwrap() {
                return Err(format!("({status}) {}", said()));
            }
            if t.elapsed() > WAIT {
                let _ = child.kill();
                let _ = child.wait();
                return Err(said());
            }
            std::thread::sleep(Duration::from_millis(100));
        };
        x.xdotool(&["mousemove", "--window", &window, "20", "20"]);
        Ok(Viewer {
            child,
            window,
            log,
            printed,
        })
    }

    /// What the viewer has written to stderr so far.
    fn said(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Waits until stderr has `count` lines starting with `prefix`; returns the last.
    fn wait_for(&self, prefix: &str, count: usize) -> String {
        let t = Instant::now();
        loop {
            let text = self.said();
            let lines: Vec<&str> = text.lines().filter(|l| l.starts_with(prefix)).collect();
            if lines.len() >= count {
                return lines[count - 1].to_string();
            }
            assert!(
                t.elapsed() < WAIT,
                "waited for '{prefix}' × {count}; the viewer said: {text}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Presses `p` and returns the picture saved (the `count`-th of the run).
    fn save(&self, x: &Xvfb, count: usize) -> (PathBuf, Vec<[u8; 3]>) {
        x.xdotool(&["key", "p"]);
        let line = self.wait_for("saved ", count);
        let path = PathBuf::from(line["saved ".len()..].split(" (").next().unwrap());
        let (_, _, px) = png(&path);
        (path, px)
    }

    /// Presses `q` and waits for the program to end well.
    fn quit(mut self, x: &Xvfb) {
        x.xdotool(&["key", "q"]);
        let t = Instant::now();
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s;
            }
            if t.elapsed() > WAIT {
                let _ = self.child.kill();
                panic!("q did not close the viewer");
            }
            std::thread::sleep(Duration::from_millis(50));
        };
        assert!(status.success(), "{status:?}: {}", self.said());
    }
}

/// Whether the window test can run here; under CI it must.
fn can_run() -> bool {
    if !cfg!(feature = "window") {
        eprintln!("tessera view was built without its window: nothing to test");
        return false;
    }
    let missing: Vec<&str> = ["Xvfb", "xdotool", "xwd"]
        .into_iter()
        .filter(|t| !on_path(t))
        .collect();
    if !missing.is_empty() {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must run the window test: {missing:?} not found (scripts/test installs xvfb, xdotool and x11-apps)"
        );
        eprintln!("skipped: {missing:?} not found (apt-get install xvfb xdotool x11-apps)");
        return false;
    }
    true
}

#[test]
fn the_window_renders_turns_saves_and_closes() {
    if !can_run() {
        return;
    }
    let dir = scratch("window");
    let x = Xvfb::start(&dir);
    let (w, h) = (240usize, 160usize);
    let out = dir.join("shot.png");
    let v = Viewer::start(
        &x,
        &dir,
        &[
            "--spp",
            "1",
            "--width",
            "240",
            "--height",
            "160",
            "-o",
            out.to_str().unwrap(),
        ],
    );

    // What the window shows is what `p` saves (above the status text at the bottom).
    let (first, shot) = v.save(&x, 1);
    assert_eq!(first, dir.join("shot_000.png"));
    assert_eq!(shot.len(), w * h);
    let (sw, sh, screen) = x.screenshot(&v.window);
    assert_eq!((sw, sh), (w, h));
    let rows = h - 40;
    assert_eq!(
        differ(&screen[..rows * w], &shot[..rows * w]),
        (0.0, 0),
        "the window shows the saved picture"
    );
    assert!(
        shot.iter().any(|p| p != &shot[0]),
        "the demo is drawn, not a flat colour"
    );

    // A drag turns the view; `w` draws the wireframe; `c` prints the view.
    let window = v.window.clone();
    x.xdotool(&[
        "mousemove",
        "--window",
        &window,
        "60",
        "80",
        "mousedown",
        "1",
        "sleep",
        "0.2",
        "mousemove",
        "--window",
        &window,
        "120",
        "95",
        "sleep",
        "0.2",
        "mouseup",
        "1",
    ]);
    x.xdotool(&["key", "w", "c"]);
    let (_, turned) = v.save(&x, 2);
    let (share, _) = differ(&turned, &shot);
    assert!(
        share > 0.2,
        "the view turned: only {share:.3} of pixels changed"
    );
    let options = v.printed.recv_timeout(WAIT).expect("c prints the view");
    assert!(options.contains("--azimuth"), "{options}");

    // The printed view renders the same picture with `tessera render`.
    let cli = dir.join("cli.png");
    let mut args = vec![
        "render", "-q", "--spp", "1", "--width", "240", "--height", "160",
    ];
    args.extend(["--lines", "wireframe"]);
    args.extend(options.split_whitespace());
    args.extend(["-o", cli.to_str().unwrap()]);
    let o = tessera(&args);
    assert!(o.status.success(), "{o:?}");
    let (_, _, rendered) = png(&cli);
    let (share, max) = differ(&rendered, &turned);
    assert!(
        share < 0.01 && max <= 8,
        "render with the printed view: {share:.4} of pixels differ, by up to {max}"
    );
    v.quit(&x);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn watch_reloads_an_edited_scene_and_keeps_the_last_good_one() {
    if !can_run() {
        return;
    }
    let dir = scratch("watch");
    let x = Xvfb::start(&dir);
    let scene = dir.join("s.toml");
    let text = |background: &str| {
        format!(
            "[render]\nwidth = 64\nheight = 48\nbackground = {background}\n\
             [[object]]\nshape = \"sphere\"\nradius = 0.5\n"
        )
    };
    // Each edit gets a later modification time, however coarse the file system's clock.
    let mut stamp = std::time::SystemTime::now();
    let write = |body: String, stamp: &mut std::time::SystemTime| {
        std::fs::write(&scene, body).unwrap();
        *stamp += Duration::from_secs(2);
        std::fs::File::options()
            .write(true)
            .open(&scene)
            .unwrap()
            .set_modified(*stamp)
            .unwrap();
    };
    write(text("[1.0, 0.0, 0.0]"), &mut stamp);
    let out = dir.join("w.png");
    let v = Viewer::start(
        &x,
        &dir,
        &[
            scene.to_str().unwrap(),
            "--watch",
            "--spp",
            "1",
            "-o",
            out.to_str().unwrap(),
        ],
    );
    let (_, red) = v.save(&x, 1);
    assert_eq!(red[0], [255, 0, 0], "the background's corner");

    write(text("[0.0, 0.0, 1.0]"), &mut stamp);
    v.wait_for("reloaded ", 1);
    let (_, blue) = v.save(&x, 2);
    assert_eq!(blue[0], [0, 0, 255], "reloaded with the new background");
    assert!(differ(&red[1..], &blue[1..]).0 > 0.0);

    // A broken edit is reported, and the last good scene stays on screen.
    write("[render\n".into(), &mut stamp);
    v.wait_for("error: ", 1);
    let (_, kept) = v.save(&x, 3);
    assert_eq!(kept, blue);
    v.quit(&x);
    let _ = std::fs::remove_dir_all(&dir);
}
