//! `flockform compare`: argument checks, progress bars, printing and exit
//! codes around the library's [`Comparison`] (every method on every seed
//! of one scenario, in parallel, summarised per metric and compared
//! pairwise over seeds against the first method).

use crate::BadInput;
use crate::output::Progress;
use flockform::experiment::{
    CompareError, CompareProgress, CompareSpec, Comparison, Job, RunRecord,
};
use flockform::guidance::GuidanceMode;
use flockform::robot::RobotPreset;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub use flockform::experiment::Speeds;

/// Parses `--speeds`: `method`, `matched`, or `VF,VA` in m/s.
pub fn parse_speeds(s: &str) -> Result<Speeds, String> {
    s.parse()
}

/// Longest folder name [`default_out`] writes before it shortens the
/// methods to their count and a hash of the list.
const MAX_NAME: usize = 96;

/// `compare`'s default output folder: `out/compare-<scenario>` followed by
/// what differs from the defaults (the methods when not all of
/// `default_methods`, the seeds when not 4 from 1, each `--param`,
/// `randomized`, `perturb<S>`, `guidance-<mode>`, `robot-<preset>`,
/// `speeds-<pair or matched>`), so comparisons of other arguments never
/// share a journal. Characters other than letters, digits and `.=+-_`
/// become `_`; a name over [`MAX_NAME`] characters names its methods as
/// `<n>methods-<hash>` instead.
pub fn default_out(spec: &CompareSpec, default_methods: &[&str]) -> PathBuf {
    let stem = Path::new(&spec.scenario)
        .file_stem()
        .map_or("scenario".into(), |s| s.to_string_lossy().into_owned());
    let mut parts = vec![format!("compare-{stem}")];
    let all_methods = spec.methods.len() == default_methods.len()
        && spec
            .methods
            .iter()
            .zip(default_methods)
            .all(|(a, b)| a == b);
    let methods = (!all_methods).then(|| spec.methods.join("+"));
    if let Some(m) = &methods {
        parts.push(m.clone());
    }
    if spec.pairs.is_some() {
        parts.push(format!("pairs{}", spec.seeds));
        if spec.first_seed != 1 {
            parts.push(format!("from{}", spec.first_seed));
        }
    } else if spec.seeds != 4 || spec.first_seed != 1 {
        let last = spec.first_seed.saturating_add(spec.seeds.saturating_sub(1));
        parts.push(format!("seeds{}-{last}", spec.first_seed));
    }
    parts.extend(spec.params.iter().map(|(k, v)| format!("{k}={v}")));
    if spec.randomize {
        parts.push("randomized".into());
    }
    if let Some(s) = spec.perturb {
        parts.push(format!("perturb{s}"));
    }
    if let Some(g) = spec.guidance {
        parts.push(match g {
            GuidanceMode::Route => "guidance-route".into(),
            GuidanceMode::None => "guidance-none".into(),
        });
    }
    if let Some(r) = spec.robot {
        let name = RobotPreset::ALL
            .iter()
            .find(|p| p.1 == r)
            .map_or("preset", |p| p.0);
        parts.push(format!("robot-{name}"));
    }
    match spec.speeds {
        Speeds::PerMethod => {}
        Speeds::Matched => parts.push("speeds-matched".into()),
        Speeds::Pair(vf, va) => parts.push(format!("speeds-{vf}_{va}")),
    }
    let clean = |s: &str| -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || ".=+-_".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    };
    let mut name = clean(&parts.join("-"));
    if name.len() > MAX_NAME
        && let Some(m) = &methods
    {
        let mut h = flockform::math::Fnv1a::default();
        h.write(m.as_bytes());
        let short = format!("{}methods-{:08x}", spec.methods.len(), h.0 as u32);
        parts[1] = short;
        name = clean(&parts.join("-"));
    }
    PathBuf::from("out").join(name)
}

/// The two bars: scenes checked, then runs.
#[derive(Default)]
pub(crate) struct Bars {
    bar: Mutex<Option<Progress>>,
}

impl Bars {
    pub(crate) fn start(&self, total: u64, unit: &str) {
        *self.bar.lock().unwrap_or_else(|p| p.into_inner()) = Some(Progress::new(total, unit));
    }
    pub(crate) fn inc(&self) {
        if let Some(b) = self.bar.lock().unwrap_or_else(|p| p.into_inner()).as_ref() {
            b.inc();
        }
    }
    pub(crate) fn finish(&self) {
        if let Some(b) = self.bar.lock().unwrap_or_else(|p| p.into_inner()).take() {
            b.finish();
        }
    }
}

impl CompareProgress for Bars {
    fn checking(&self, total: u64) {
        self.start(total, "scenes checked");
    }
    fn checked(&self) {
        self.inc();
    }
    fn running(&self, todo: u64, kept: usize, total: usize, journal: &Path) {
        self.finish();
        if kept > 0 {
            eprintln!(
                "resuming: {kept} of {total} runs already done (kept in {})",
                journal.display()
            );
        }
        self.start(todo, "runs");
    }
    fn finished(&self, _: &Job, _: &RunRecord) {
        self.inc();
    }
    fn done(&self) {
        self.finish();
    }
}

/// Maps a comparison error to the CLI's: bad input (exit 2), an
/// interruption (exit 130), or a failure whose chain `main` inspects.
fn compare_error(e: CompareError) -> anyhow::Error {
    match e {
        e @ (CompareError::Bad(_) | CompareError::Journal { .. }) => BadInput(e.to_string()).into(),
        e @ CompareError::Interrupted { .. } => crate::Interrupted(e.to_string()).into(),
        other => anyhow::Error::new(other),
    }
}

/// Runs the comparison `spec` into `out` and prints its table.
pub fn compare(spec: CompareSpec, out: &Path) -> anyhow::Result<()> {
    let bars = Bars::default();
    let comparison = Comparison::prepare(spec, &bars).map_err(compare_error);
    bars.finish();
    let comparison = comparison?.with_command(std::env::args().collect());
    for w in comparison.warnings() {
        eprintln!("{w}");
    }
    let result = comparison
        .run_in(out, crate::interrupt_flag(), &bars)
        .map_err(compare_error)?;
    say!("{}", result.markdown);
    say!(
        "wrote {} (table.md, summary.csv/json, runs.csv/json, paired.csv/json, bar_*.svg/png, plan.toml, meta.json)",
        out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(methods: &[&str]) -> CompareSpec {
        let mut s = CompareSpec::new("tunnel", 4);
        s.methods = methods.iter().map(|m| m.to_string()).collect();
        s
    }

    const ALL: [&str; 3] = ["frf", "mdrrf-ls", "orca"];

    #[test]
    fn default_compare_folder_names_what_differs_from_the_defaults() {
        let name = |s: &CompareSpec| default_out(s, &ALL).display().to_string();
        assert_eq!(name(&spec(&ALL)), "out/compare-tunnel");
        assert_eq!(name(&spec(&["orca", "frf"])), "out/compare-tunnel-orca+frf");
        let mut s = spec(&["mdrrf-ls", "frf"]);
        s.speeds = Speeds::Matched;
        s.robot = Some(RobotPreset::Noisy);
        s.seeds = 20;
        assert_eq!(
            name(&s),
            "out/compare-tunnel-mdrrf-ls+frf-seeds1-20-robot-noisy-speeds-matched"
        );
        let mut s = CompareSpec::new("scenarios/my room.toml", 4);
        s.methods = ALL.iter().map(|m| m.to_string()).collect();
        s.params = vec![("bends".into(), "3".into())];
        s.randomize = true;
        s.perturb = Some(0.1);
        s.guidance = Some(GuidanceMode::None);
        s.speeds = Speeds::Pair(0.1, 0.12);
        assert_eq!(
            name(&s),
            "out/compare-my_room-bends=3-randomized-perturb0.1-guidance-none-speeds-0.1_0.12"
        );
    }

    #[test]
    fn default_compare_folders_of_other_arguments_differ() {
        let mut seen = std::collections::BTreeSet::new();
        let variants: Vec<CompareSpec> = vec![
            spec(&ALL),
            spec(&["frf", "orca"]),
            spec(&["orca", "frf"]),
            {
                let mut s = spec(&ALL);
                s.first_seed = 5;
                s
            },
            {
                let mut s = spec(&ALL);
                s.guidance = Some(GuidanceMode::Route);
                s
            },
            {
                let mut s = spec(&ALL);
                s.speeds = Speeds::Pair(0.05, 0.06);
                s
            },
        ];
        for v in &variants {
            assert!(
                seen.insert(default_out(v, &ALL)),
                "{:?}",
                default_out(v, &ALL)
            );
        }
    }

    #[test]
    fn a_long_method_list_is_shortened_to_a_count_and_a_hash() {
        let many: Vec<String> = (0..30).map(|i| format!("method-number-{i}")).collect();
        let refs: Vec<&str> = many.iter().map(String::as_str).collect();
        let a = default_out(&spec(&refs[..29]), &ALL);
        let b = default_out(&spec(&refs[1..]), &ALL);
        let text = a.display().to_string();
        assert!(text.len() <= MAX_NAME + 4, "{text}");
        assert!(text.starts_with("out/compare-tunnel-29methods-"), "{text}");
        assert_ne!(a, b);
    }
}
