//! Issue 11's table: bad or extreme input of every class (scenario files,
//! files that are not files, command-line values, generator parameters,
//! recordings, output folders). Each case must exit 2 — never panic, never
//! hang — with a message holding the words listed, and finish within
//! [`LIMIT_S`] seconds (a hang guard, not a speed test).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A case taking longer than this counts as a hang, s.
const LIMIT_S: u64 = 60;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs the binary with a hang guard; returns (exit code, stderr).
fn run_guarded(args: &[String]) -> (Option<i32>, String, f64) {
    let t0 = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_flockform"))
        .args(args)
        .current_dir(repo())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("flockform starts");
    let mut err_pipe = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err_pipe.read_to_string(&mut s);
        s
    });
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if t0.elapsed() > Duration::from_secs(LIMIT_S) {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let err = reader.join().unwrap();
    (
        status.and_then(|s| s.code()),
        err,
        t0.elapsed().as_secs_f64(),
    )
}

fn shown(name: &str) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_flockform"))
        .args(["scenarios", "show", name])
        .output()
        .unwrap();
    String::from_utf8(o.stdout).unwrap()
}

/// One line of the table: what to run and what the message must say.
struct Case {
    name: String,
    args: Vec<String>,
    needles: Vec<&'static str>,
}

struct Table {
    dir: PathBuf,
    corridor: String,
    cases: Vec<Case>,
}

impl Table {
    fn file(&self, name: &str, text: &str) -> String {
        let p = self.dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    }
    /// `validate` on the corridor with `from` replaced by `to`.
    fn edit(&mut self, name: &str, from: &str, to: &str, needles: &[&'static str]) {
        assert!(
            self.corridor.contains(from),
            "{name}: `{from}` not in corridor"
        );
        let text = self.corridor.replacen(from, to, 1);
        let f = self.file(&format!("{name}.toml"), &text);
        self.add(name, &["validate", &f], needles);
    }
    /// `validate` on the corridor with `extra` appended.
    fn append(&mut self, name: &str, extra: &str, needles: &[&'static str]) {
        let text = format!("{}\n{extra}\n", self.corridor);
        let f = self.file(&format!("{name}.toml"), &text);
        self.add(name, &["validate", &f], needles);
    }
    fn add(&mut self, name: &str, args: &[&str], needles: &[&'static str]) {
        self.cases.push(Case {
            name: name.into(),
            args: args.iter().map(|s| s.to_string()).collect(),
            needles: needles.to_vec(),
        });
    }
}

#[test]
fn sixty_and_more_bad_inputs_exit_2_with_a_clear_message_and_no_hang() {
    let tmp = tempfile::tempdir().unwrap();
    let mut t = Table {
        dir: tmp.path().to_path_buf(),
        corridor: shown("corridor"),
        cases: Vec::new(),
    };
    let out = |t: &Table, n: &str| t.dir.join(n).to_str().unwrap().to_string();

    // --- Scenario files: syntax, schema, values, geometry.
    t.edit(
        "syntax",
        "seed = 1",
        "seed = = 1",
        &["syntax.toml:6:", "extra `=`"],
    );
    t.edit(
        "unknown-field",
        "seed = 1",
        "seed = 1\nsped = 2",
        &["unknown field `sped`"],
    );
    t.edit(
        "string-for-number",
        "agents = 15",
        "agents = \"x\"",
        &["whole number"],
    );
    t.edit(
        "negative-count",
        "agents = 15",
        "agents = -3",
        &["-3", "whole number"],
    );
    t.edit(
        "datetime",
        "dt = 0.05",
        "dt = 1979-05-27T07:32:00Z",
        &["date/time", "number"],
    );
    t.edit("nan-dt", "dt = 0.05", "dt = nan", &["dt", "finite"]);
    t.edit(
        "inf-time",
        "time_limit = 500.0",
        "time_limit = inf",
        &["time_limit", "finite"],
    );
    t.edit("zero-dt", "dt = 0.05", "dt = 0.0", &["dt"]);
    t.edit(
        "huge-dt",
        "dt = 0.05",
        "dt = 1.0",
        &["`dt`", "unseen", "hint"],
    );
    t.edit(
        "long-time",
        "time_limit = 500.0",
        "time_limit = 1e7",
        &["time_limit"],
    );
    t.edit("zero-agents", "agents = 15", "agents = 0", &["agents"]);
    t.edit(
        "million-agents",
        "agents = 15",
        "agents = 1000000",
        &["agents", "100000"],
    );
    t.edit(
        "three-coords",
        "min = [-2.0, -2.0]",
        "min = [-2.0, -2.0, 0.0]",
        &["world.min", "two"],
    );
    t.edit(
        "one-coord",
        "max = [13.5, 2.0]",
        "max = [13.5]",
        &["one-coord.toml:13", "two numbers"],
    );
    t.edit(
        "inverted-world",
        "max = [13.5, 2.0]",
        "max = [-13.5, -2.0]",
        &["world.max"],
    );
    t.edit(
        "far-world",
        "max = [13.5, 2.0]",
        "max = [13.5, 2e6]",
        &["too far", "1e5"],
    );
    t.edit(
        "start-outside",
        "position = [-0.6, 0.0]",
        "position = [-50.0, 0.0]",
        &["start"],
    );
    t.edit(
        "start-in-wall",
        "position = [-0.6, 0.0]",
        "position = [5.5, 1.3]",
        &["start", "obstacle"],
    );
    t.edit(
        "negative-size",
        "size = [3.5, 0.5]",
        "size = [-3.5, 0.5]",
        &["size"],
    );
    t.edit(
        "unknown-kind",
        "kind = \"rectangle\"",
        "kind = \"blob\"",
        &["blob"],
    );
    t.edit(
        "unknown-method",
        "name = \"mdrrf-ls\"",
        "name = \"teleport\"",
        &["teleport", "hint"],
    );
    t.edit(
        "escape-name",
        "name = \"corridor\"",
        "name = \"../../escape\"",
        &["name", "output folder"],
    );
    t.edit(
        "empty-name",
        "name = \"corridor\"",
        "name = \"\"",
        &["name"],
    );
    t.edit(
        "giant-formation",
        "a_f = 1.10",
        "a_f = 30.0",
        &["formation.a_f", "freeze"],
    );
    t.append(
        "bow-tie",
        "[[world.obstacles]]\nkind = \"polygon\"\npoints = [[11.0, 1.0], [12.0, 1.5], [12.0, 1.0], [11.0, 1.5]]",
        &["crosses itself"],
    );
    t.append(
        "two-point-polygon",
        "[[world.obstacles]]\nkind = \"polygon\"\npoints = [[11.0, 1.0], [12.0, 1.5]]",
        &["at least 3 points"],
    );
    let ring: String = (0..48)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 48.0;
            format!(
                "[[world.obstacles]]\nkind = \"circle\"\ncenter = [{:.3}, {:.3}]\nradius = 0.1\n",
                11.5 + 1.2 * a.cos(),
                1.2 * a.sin()
            )
        })
        .collect();
    t.append(
        "goal-walled-in",
        &ring,
        &["goal", "no free way connects them"],
    );
    let walled = format!("{}\n[guidance]\nmode = \"none\"\n\n{ring}", t.corridor);
    let f = t.file("goal-walled-in-none.toml", &walled);
    t.add(
        "goal-walled-in-no-guidance",
        &["validate", &f],
        &["not connected", "walled in"],
    );
    t.append(
        "wall-across",
        "[[world.obstacles]]\nkind = \"wall\"\npoints = [[7.0, -60.0], [7.0, 60.0]]\nthickness = 0.1",
        &["goal", "no route"],
    );
    let big: String = (0..25_000)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 25_000.0;
            format!("[{:.5}, {:.5}]", 12.5 + 0.3 * a.cos(), 1.5 + 0.3 * a.sin())
        })
        .collect::<Vec<_>>()
        .join(", ");
    t.append(
        "huge-polygon",
        &format!("[[world.obstacles]]\nkind = \"polygon\"\npoints = [{big}]"),
        &["25000 points", "20000"],
    );
    t.append(
        "group-and-start",
        "[[groups]]\nname = \"a\"\nstart = { position = [-0.6, 0.0] }\ngoal = { position = [11.5, 0.0] }",
        &["[[groups]]"],
    );
    t.edit(
        "stall-zero",
        "time_limit = 500.0",
        "time_limit = 500.0\nstall_time = 0.0",
        &["stall_time"],
    );
    let f = t.file("empty.toml", "");
    t.add("empty-file", &["validate", &f], &["missing field"]);
    let f = t.file("binary.toml", "\u{0}\u{1}\u{2}garbage\u{7f}");
    t.add("binary-file", &["validate", &f], &["hint"]);

    // --- Files that are not regular files, or too large.
    t.add(
        "dev-zero",
        &["validate", "/dev/zero"],
        &["/dev/zero", "not a regular file"],
    );
    let d = out(&t, "a-folder");
    std::fs::create_dir(&d).unwrap();
    t.add("folder", &["validate", &d], &["a folder, not a file"]);
    t.add(
        "missing",
        &["validate", "/no/such/scenario.toml"],
        &["no such"],
    );
    let lp = t.dir.join("loop.toml");
    std::os::unix::fs::symlink(&lp, &lp).unwrap();
    t.add(
        "symlink-loop",
        &["validate", lp.to_str().unwrap()],
        &["symbolic links"],
    );
    let huge = t.file("huge.toml", &"# padding padding padding\n".repeat(700_000));
    t.add("oversized", &["validate", &huge], &["MiB"]);

    // --- Command-line values.
    t.add(
        "threads-0",
        &["run", "corridor", "--threads", "0"],
        &["--threads"],
    );
    t.add(
        "threads-huge",
        &["run", "corridor", "--threads", "1000000"],
        &["--threads", "1024"],
    );
    t.add(
        "bench-steps",
        &["bench", "corridor", "--steps", "1000000000000"],
        &["--steps"],
    );
    t.add(
        "seeds-0",
        &["compare", "corridor", "--seeds", "0"],
        &["--seeds"],
    );
    t.add(
        "seeds-huge",
        &["compare", "corridor", "--seeds", "100000"],
        &["--seeds", "10000"],
    );
    t.add(
        "seed-word",
        &["run", "corridor", "--seed", "abc"],
        &["--seed"],
    );
    t.add(
        "agents-word",
        &["run", "corridor", "--agents", "many"],
        &["--agents"],
    );
    t.add(
        "gif-width",
        &["run", "corridor", "--gif-width", "8192"],
        &["--gif-width", "4096"],
    );
    t.add("fps-0", &["run", "corridor", "--fps", "0"], &["--fps"]);
    t.add(
        "times-word",
        &["run", "corridor", "--times", "1,2,x"],
        &["--times"],
    );
    let many: String = (0..10_000)
        .map(|k| k.to_string())
        .collect::<Vec<_>>()
        .join(",");
    t.add(
        "times-many",
        &["run", "corridor", "--times", &many],
        &["--times", "48"],
    );
    t.add(
        "perturb-big",
        &["run", "corridor", "--perturb", "2"],
        &["perturb", "0.5"],
    );
    t.add(
        "method-unknown",
        &["run", "corridor", "--method", "nope"],
        &["nope"],
    );
    t.add(
        "outputs-bogus",
        &["run", "corridor", "--outputs", "bogus"],
        &["bogus"],
    );
    t.add(
        "guidance-bogus",
        &["run", "corridor", "--guidance", "maybe"],
        &["--guidance"],
    );
    t.add(
        "speeds-bad",
        &["compare", "corridor", "--speeds", "1,2,3"],
        &["--speeds"],
    );
    t.add(
        "methods-twice",
        &["compare", "corridor", "--methods", "frf,frf"],
        &["twice"],
    );
    t.add(
        "methods-empty",
        &["compare", "corridor", "--methods", ""],
        &["--methods"],
    );
    t.add(
        "randomize-file",
        &["compare", "corridor", "--randomize"],
        &["--randomize"],
    );
    t.add("unknown-builtin", &["run", "tunnle"], &["tunnle"]);

    // --- Generator parameters.
    t.add(
        "param-unknown",
        &["run", "tunnel", "--param", "wdth=3"],
        &["wdth"],
    );
    t.add(
        "param-word",
        &["run", "tunnel", "--param", "narrow_width=wide"],
        &["narrow_width"],
    );
    t.add(
        "param-range",
        &["run", "tunnel", "--param", "narrow_width=1e9"],
        &["narrow_width", "range"],
    );
    t.add(
        "param-nan",
        &["run", "u-gap", "--param", "width=nan"],
        &["width"],
    );
    t.add(
        "param-rule",
        &[
            "run",
            "u-gap",
            "--param",
            "cup_width=2",
            "--param",
            "width=2.4",
        ],
        &["cup_width"],
    );
    t.add(
        "param-no-equals",
        &["run", "tunnel", "--param", "bend_deg"],
        &["NAME=VALUE"],
    );
    t.add(
        "param-on-file",
        &["run", "corridor", "--param", "width=3"],
        &["width"],
    );

    // --- Recordings (render).
    let rec = out(&t, "rec");
    let made = Command::new(env!("CARGO_BIN_EXE_flockform"))
        .args([
            "run",
            "corridor",
            "--outputs",
            "summary,recording",
            "--out",
            &rec,
        ])
        .output()
        .unwrap();
    assert!(made.status.success());
    let lines: Vec<String> = std::fs::read_to_string(Path::new(&rec).join("recording.jsonl"))
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    let variant =
        |t: &mut Table, name: &str, edit: &dyn Fn(&mut Vec<String>), needles: &[&'static str]| {
            let d = t.dir.join(format!("rec-{name}"));
            std::fs::create_dir(&d).unwrap();
            std::fs::copy(
                Path::new(&rec).join("scenario.toml"),
                d.join("scenario.toml"),
            )
            .unwrap();
            let mut l = lines.clone();
            edit(&mut l);
            std::fs::write(d.join("recording.jsonl"), l.join("\n") + "\n").unwrap();
            let ds = d.to_str().unwrap().to_string();
            t.add(
                &format!("recording-{name}"),
                &["render", &ds, "--outputs", "sheet"],
                needles,
            );
        };
    let frame_at = lines.iter().position(|l| l.starts_with("{\"t\":")).unwrap() + 3;
    variant(
        &mut t,
        "huge-x",
        &|l| {
            let k = l[frame_at].find("\"a\":[").unwrap() + 5;
            let end = k + l[frame_at][k..].find(',').unwrap();
            l[frame_at].replace_range(k..end, "1e308");
        },
        &["agent 0", "within"],
    );
    variant(
        &mut t,
        "reversed",
        &|l| {
            let n = l.len();
            l[frame_at..n - 1].reverse();
        },
        &["time order"],
    );
    variant(
        &mut t,
        "negative-dt",
        &|l| l[0] = l[0].replacen("\"dt\":0.05", "\"dt\":-0.05", 1),
        &["dt"],
    );
    variant(
        &mut t,
        "truncated",
        &|l| {
            l.truncate(frame_at + 2);
            let h = l[frame_at + 1].len() / 2;
            l[frame_at + 1].truncate(h);
        },
        &["recording.jsonl"],
    );
    variant(
        &mut t,
        "no-end",
        &|l| {
            l.pop();
        },
        &["closing line"],
    );
    variant(
        &mut t,
        "not-json",
        &|l| l[0] = "hello".into(),
        &["not a flockform recording"],
    );
    variant(
        &mut t,
        "other-format",
        &|l| l[0] = l[0].replacen("flockform-recording", "other", 1),
        &["format"],
    );
    variant(
        &mut t,
        "agents-mismatch",
        &|l| l[0] = l[0].replacen("\"agents\":15", "\"agents\":14", 1),
        &["goals"],
    );
    t.add(
        "render-missing",
        &["render", &out(&t, "nowhere")],
        &["cannot read"],
    );
    let norec = out(&t, "norec");
    std::fs::create_dir(&norec).unwrap();
    std::fs::copy(
        Path::new(&rec).join("scenario.toml"),
        Path::new(&norec).join("scenario.toml"),
    )
    .unwrap();
    t.add(
        "render-no-recording",
        &["render", &norec],
        &["recording", "no such file"],
    );
    t.add(
        "render-times-late",
        &["render", &rec, "--times", "0,99999"],
        &["--times", "after the end"],
    );

    // --- Output folders.
    let afile = t.file("afile", "x");
    let under = format!("{afile}/sub");
    t.add(
        "out-under-file",
        &["run", "corridor", "--outputs", "summary", "--out", &under],
        &["cannot create the output folder"],
    );
    t.add(
        "compare-out-file",
        &[
            "compare",
            "corridor",
            "--methods",
            "frf",
            "--seeds",
            "1",
            "--out",
            &afile,
        ],
        &["names a file, not a folder"],
    );
    t.add("render-out-file", &["render", &afile], &["cannot read"]);

    // --- Issue 29: the second adversarial round.
    let route_at = lines
        .iter()
        .position(|l| l.starts_with("{\"route\""))
        .expect("the corridor plans a route");
    for (name, p) in [
        ("empty", "[]"),
        ("one-point", "[1.0,2.0]"),
        ("odd", "[1.0,2.0,3.0]"),
    ] {
        variant(
            &mut t,
            &format!("route-{name}"),
            &|l| {
                let k = l[route_at].find("\"p\":").unwrap() + 4;
                let end = k + l[route_at][k..].find(']').unwrap() + 1;
                l[route_at].replace_range(k..end, p);
            },
            &["recording.jsonl:", "route", "two points"],
        );
    }
    variant(
        &mut t,
        "late-frame",
        &|l| {
            let end = l[frame_at].find(',').unwrap();
            l[frame_at].replace_range(5..end, "1e15");
        },
        &["recording.jsonl:", "t = 1000000000000000"],
    );
    t.append(
        "w-sens-nine",
        "[method.mdrrf.morph]\nw_sens = [4.0, 3.0, 2.0, 1.0, 0.0, 1.0, 2.0, 3.0, 9.0]",
        &["w_sens", "has 9 numbers", "exactly 8"],
    );
    let crossing = std::fs::read_to_string(repo().join("scenarios/crossing.toml")).unwrap();
    let same_goal = crossing.replacen(
        "goal = { position = [0.0, 7.0], heading_deg = 90.0 }",
        "goal = { position = [7.0, 0.0], heading_deg = 0.0 }",
        1,
    );
    assert_ne!(same_goal, crossing);
    let f = t.file("same-goal.toml", &same_goal);
    let default_clash = crossing
        .replacen("name = \"east\"", "name = \"g1\"", 1)
        .replacen("name = \"north\"", "", 1);
    let clash_file = t.file("default-name-clash.toml", &default_clash);
    t.add(
        "group-named-like-a-default",
        &["validate", &clash_file],
        &["`groups[0].name`", "the default name of groups[1]"],
    );
    t.add(
        "groups-same-goal",
        &["validate", &f],
        &["groups[1].goal.position", "could never all arrive"],
    );
    let compare_into = |out: &str| {
        [
            "compare",
            "corridor",
            "--methods",
            "frf",
            "--seeds",
            "1",
            "--out",
            out,
        ]
        .map(String::from)
    };
    let on_map = |map: &str| {
        [
            "run", "--map", map, "--start", "2.5,2.5", "--goal", "14.2,5.0",
        ]
        .map(String::from)
    };
    let input = format!("{rec}/scenario.toml");
    let (wrap, late) = (out(&t, "wrap"), out(&t, "late"));
    let mut first_seed = compare_into(&wrap).to_vec();
    first_seed[5] = "2".into(); // --seeds 2
    first_seed.extend(["--first-seed", "18446744073709551615"].map(String::from));
    let mut speeds = compare_into(&wrap).to_vec();
    speeds.extend(["--speeds", "1e9,1e9"].map(String::from));
    let cmp = out(&t, "a-comparison");
    std::fs::create_dir(&cmp).unwrap();
    std::fs::write(Path::new(&cmp).join("table.md"), "# mine\n").unwrap();
    let jdir = out(&t, "journal-folder");
    std::fs::create_dir_all(Path::new(&jdir).join("journal.jsonl")).unwrap();
    let jv3 = out(&t, "journal-v3");
    std::fs::create_dir(&jv3).unwrap();
    std::fs::write(
        Path::new(&jv3).join("journal.jsonl"),
        "{\"flockform_journal\":3,\"key\":\"x\"}\n",
    )
    .unwrap();
    let corridor_file = t.file("as-map.toml", &t.corridor.clone());
    let rooms_text = std::fs::read_to_string(repo().join("scenarios/maps/rooms.yaml")).unwrap();
    let image = repo().join("scenarios/maps/rooms.png");
    let rooms_text = rooms_text.replacen(
        "image: rooms.png",
        &format!("image: {}", image.display()),
        1,
    );
    let deep = t.file(
        "deep.yaml",
        &format!("{rooms_text}extra: {}\n", "[".repeat(200_000)),
    );
    let nan_yaw = t.file(
        "nan-yaw.yaml",
        &rooms_text.replacen("origin: [0.0, 0.0, 0.0]", "origin: [0.0, 0.0, .nan]", 1),
    );
    let words = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let cases: Vec<(&str, Vec<String>, &[&'static str])> = vec![
        (
            "gif-and-no-gif",
            words(&["run", "corridor", "--outputs", "gif", "--no-gif"]),
            &["--outputs names gif", "--no-gif"],
        ),
        (
            "sheet-and-no-render",
            words(&["run", "corridor", "--outputs", "sheet", "--no-render"]),
            &["--no-render", "sheet"],
        ),
        (
            "render-gif-and-no-gif",
            words(&["render", &rec, "--outputs", "gif", "--no-gif"]),
            &["--no-gif"],
        ),
        (
            "first-seed-wraps",
            first_seed,
            &["--first-seed", "wrap to 0", "at most 18446744073709551614"],
        ),
        ("speeds-too-fast", speeds, &["--speeds", "(0, 10] m/s"]),
        (
            "times-past-the-limit",
            words(&["run", "corridor", "--times", "0,99999", "--out", &late]),
            &["--times", "time limit", "never reaches it"],
        ),
        (
            "run-overwrites-its-input",
            words(&["run", &input, "--outputs", "summary", "--out", &rec]),
            &["would overwrite this input file", "scenario.toml"],
        ),
        (
            "compare-into-a-run",
            compare_into(&rec).to_vec(),
            &["holds a run", "summary.json"],
        ),
        (
            "run-into-a-comparison",
            words(&["run", "corridor", "--outputs", "summary", "--out", &cmp]),
            &["holds a comparison", "table.md"],
        ),
        (
            "journal-is-a-folder",
            compare_into(&jdir).to_vec(),
            &["journal.jsonl", "not a journal file (a folder)", "hint"],
        ),
        (
            "journal-of-a-later-version",
            compare_into(&jv3).to_vec(),
            &["format 3", "reads formats 1 to 2"],
        ),
        (
            "map-given-a-toml",
            on_map(&corridor_file).to_vec(),
            &["looks like a TOML file", "--map"],
        ),
        (
            "map-deep-nesting",
            on_map(&deep).to_vec(),
            &["levels deep", "deep.yaml"],
        ),
        (
            "map-nan-yaw",
            on_map(&nan_yaw).to_vec(),
            &["origin", "finite"],
        ),
    ];
    for (name, args, needles) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        t.add(name, &args, needles);
    }

    assert!(t.cases.len() >= 60, "{} cases", t.cases.len());
    let mut failures = Vec::new();
    let mut slowest = (0.0, String::new());
    for c in &t.cases {
        let (code, err, secs) = run_guarded(&c.args);
        if secs > slowest.0 {
            slowest = (secs, c.name.clone());
        }
        let missing: Vec<&str> = c
            .needles
            .iter()
            .copied()
            .filter(|n| !err.contains(n))
            .collect();
        if code != Some(2) || err.contains("panicked") || !missing.is_empty() {
            failures.push(format!(
                "{}: exit {code:?} after {secs:.1} s, missing {missing:?}\n    {}",
                c.name,
                err.trim().replace('\n', "\n    ")
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        t.cases.len(),
        failures.join("\n")
    );
    eprintln!(
        "{} cases; slowest {:.1} s ({})",
        t.cases.len(),
        slowest.0,
        slowest.1
    );
}

/// A path that is not UTF-8 is named by its flag (or its position) with
/// the rule that paths must be UTF-8, exit 2 — not the argument parser's
/// generic message.
#[cfg(unix)]
#[test]
fn a_non_utf8_argument_is_named_and_paths_must_be_utf8() {
    use std::ffi::OsString;
    use std::os::unix::ffi::OsStringExt;
    let bytes = |b: &[u8]| OsString::from_vec(b.to_vec());
    let cases: [(Vec<OsString>, &str); 3] = [
        (
            vec![
                "run".into(),
                "corridor".into(),
                "--out".into(),
                bytes(b"/tmp/bad\xff"),
            ],
            "the value of --out",
        ),
        (
            vec!["run".into(), "corridor".into(), bytes(b"--out=/tmp/\xfe")],
            "the value of --out",
        ),
        (
            vec!["validate".into(), bytes(b"corr\xffidor.toml")],
            "argument 2",
        ),
    ];
    for (args, names) in cases {
        let o = Command::new(env!("CARGO_BIN_EXE_flockform"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(names) && err.contains("not valid UTF-8") && err.contains("must be UTF-8"),
            "{args:?}: {err}"
        );
    }
}

/// A comparison's journal line carries its key: a line copied from a
/// comparison with the same scenario, methods and seeds but other
/// settings (`--robot wheeled`) is refused by its line number; two
/// different lines for one (method, seed) are refused naming both lines.
/// Neither refusal changes the journal.
#[test]
fn a_journal_line_of_another_comparison_or_a_second_record_is_refused_by_its_lines() {
    let dir = tempfile::tempdir().unwrap();
    let compare = |out: &Path, extra: &[&str]| {
        let mut args = vec!["compare", "corridor", "--methods", "frf", "--seeds", "1"];
        args.extend_from_slice(extra);
        args.extend(["--out", out.to_str().unwrap()]);
        run_guarded(&args.iter().map(|s| s.to_string()).collect::<Vec<_>>())
    };
    let (x, y) = (dir.path().join("x"), dir.path().join("y"));
    assert_eq!(compare(&x, &[]).0, Some(0));
    assert_eq!(compare(&y, &["--robot", "wheeled"]).0, Some(0));
    let journal = |d: &Path| std::fs::read_to_string(d.join("journal.jsonl")).unwrap();
    let (jx, jy) = (journal(&x), journal(&y));
    let lines = |t: &str| t.lines().map(String::from).collect::<Vec<_>>();
    let (lx, ly) = (lines(&jx), lines(&jy));
    assert_eq!((lx.len(), ly.len()), (2, 2), "{jx}\n{jy}");
    assert_ne!(lx[1], ly[1], "the wheeled robot's run differs");
    let key = |header: &str| {
        let v: serde_json::Value = serde_json::from_str(header).unwrap();
        v["key"].as_str().unwrap().to_string()
    };
    let (kx, ky) = (key(&lx[0]), key(&ly[0]));
    // y's run in x's journal, in place of x's own.
    let copied = format!("{}\n{}\n", lx[0], ly[1]);
    // y's run with x's key written in: a second record of frf on seed 1.
    let edited = format!("{jx}{}\n", ly[1].replacen(&ky, &kx, 1));
    for (text, needles) in [
        (copied, &[":2:", "another comparison", "hint:"][..]),
        (edited, &[":3:", "lines 2 and 3", "frf on seed 1"][..]),
    ] {
        std::fs::write(x.join("journal.jsonl"), &text).unwrap();
        let (code, err, _) = compare(&x, &[]);
        assert_eq!(code, Some(2), "{err}");
        for n in needles {
            assert!(err.contains(n), "missing {n:?}: {err}");
        }
        assert_eq!(journal(&x), text, "the journal is left as it was");
    }
}
