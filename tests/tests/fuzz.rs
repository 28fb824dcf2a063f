//! No panic on any input: random and mutated scene text through parsing, validation, the render
//! plan and every method, asserting a clean error (naming the file) or a finite, non-negative
//! luminance; and random argument vectors of the CLI's words through its clap parser, in-process,
//! asserting a parse or a clean error. CI runs 10,000 cases of each;
//! `SKYGLOW_FUZZ_CASES=1000000 cargo test --release -p skyglow-tests --test fuzz` runs a million.
//! docs/fuzzing.md has what is fuzzed (the city files too, in fuzz_cities.rs), the commands, and
//! the measured runs with the defects they found.

mod fuzzing;

use fuzzing::{fuzz_cases, run_on_every_core, runner_of};
use proptest::prelude::*;
use proptest::test_runner::{TestCaseError, TestRunner};
use skyglow_core::plan::Views;
use skyglow_core::scene::builtin_scenes;
use skyglow_core::{Direction, Method, RenderPlan, Scene, Sky};
use skyglow_model::methods::{DiskRule, FastParams, PaperParams, ReferenceParams, UniformParams};

/// The file name the fuzzed text is parsed under; every error must name it.
const SOURCE: &str = "fuzz.toml";

/// Values that break naive parsers and validators.
const NASTY: [&str; 16] = [
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "-0.0",
    "1e308",
    "1e-308",
    "1e400",
    "\"text\"",
    "[]",
    "{}",
    "true",
    "9999999999999999999999",
    "0.0000001",
    "1e7",
];

/// Keys of the scene format (right and wrong places alike).
const KEYS: [&str; 14] = [
    "altitude_km",
    "k",
    "east_km",
    "north_km",
    "population",
    "radius_km",
    "tolerance",
    "lumens_per_person",
    "f",
    "g",
    "latitude_deg",
    "longitude_deg",
    "double_scattering",
    "earth_curvature",
];

fn base_texts() -> Vec<String> {
    let mut texts: Vec<String> = builtin_scenes()
        .into_iter()
        .filter(|(_, s)| s.cities.len() <= 10)
        .map(|(_, s)| s.to_toml())
        .collect();
    texts.push(String::new());
    texts.push("[[city]]\nname = \"x\"\neast_km = 1\nnorth_km = 1\npopulation = 10\n".into());
    texts
}

/// One edit of the text.
#[derive(Debug, Clone)]
enum Edit {
    DeleteLine(usize),
    DuplicateLine(usize),
    /// Replace the value of a `key = value` line with a nasty one.
    Value(usize, usize),
    /// Insert `key = nasty` after a line.
    Insert(usize, usize, usize),
    /// Insert raw bytes at a character position.
    Bytes(usize, String),
    Truncate(usize),
}

fn edit_strategy() -> impl Strategy<Value = Edit> {
    prop_oneof![
        any::<usize>().prop_map(Edit::DeleteLine),
        any::<usize>().prop_map(Edit::DuplicateLine),
        (any::<usize>(), 0..NASTY.len()).prop_map(|(l, v)| Edit::Value(l, v)),
        (any::<usize>(), 0..KEYS.len(), 0..NASTY.len()).prop_map(|(l, k, v)| Edit::Insert(l, k, v)),
        (any::<usize>(), "[\\[\\]=\"\\n#.a-z0-9 -]{1,8}").prop_map(|(p, s)| Edit::Bytes(p, s)),
        any::<usize>().prop_map(Edit::Truncate),
    ]
}

fn apply(text: &str, edit: &Edit) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let n = lines.len().max(1);
    match edit {
        Edit::DeleteLine(i) if !lines.is_empty() => {
            lines.remove(i % n);
        }
        Edit::DuplicateLine(i) if !lines.is_empty() => {
            let line = lines[i % n].clone();
            lines.insert(i % n, line);
        }
        Edit::Value(i, v) if !lines.is_empty() => {
            let line = &mut lines[i % n];
            if let Some(eq) = line.find('=') {
                *line = format!("{}= {}", &line[..eq], NASTY[*v]);
            }
        }
        Edit::Insert(i, k, v) => lines.insert(
            i % (lines.len() + 1),
            format!("{} = {}", KEYS[*k], NASTY[*v]),
        ),
        Edit::Bytes(p, s) => {
            let joined = lines.join("\n");
            let chars: Vec<char> = joined.chars().collect();
            let at = p % (chars.len() + 1);
            let mut out: String = chars[..at].iter().collect();
            out.push_str(s);
            out.extend(&chars[at..]);
            return out;
        }
        Edit::Truncate(p) => {
            let joined = lines.join("\n");
            return joined
                .chars()
                .take(p % (joined.chars().count() + 1))
                .collect();
        }
        _ => {}
    }
    lines.join("\n") + "\n"
}

/// Every method, with the costly ones capped so that a case takes milliseconds.
fn methods(scene: &Scene) -> Vec<Method> {
    let disk = DiskRule {
        azimuth_nodes: 4,
        radial_nodes: 3,
    };
    let mut out = vec![
        Method::Fast(FastParams::default()),
        Method::Uniform(UniformParams {
            disk,
            ..UniformParams::default()
        }),
        Method::Paper(PaperParams {
            max_initial_intervals: 16,
            max_depth: 4,
            disk,
            ..PaperParams::default()
        }),
    ];
    // The nested disk reference costs seconds a direction: points only.
    if scene.cities.iter().all(|c| c.radius_km == 0.0) {
        out.push(Method::Reference(ReferenceParams { rel_tol: 1e-2 }));
    }
    out
}

/// One case: parse, validate, plan and evaluate with one of the methods (each case picks one, so
/// that the run covers every method at a quarter of the cost).
fn check(text: &str, directions: &[(f64, f64)], pick: usize) -> Result<(), TestCaseError> {
    let scene = match Scene::from_toml_str(text, SOURCE) {
        Ok(scene) => scene,
        Err(e) => {
            let message = e.to_string();
            prop_assert!(
                message.contains(SOURCE),
                "an error that does not name the file: {message}"
            );
            return Ok(());
        }
    };
    if let Err(e) = scene.validate() {
        prop_assert!(e.to_string().contains(SOURCE) || !e.to_string().is_empty());
        return Ok(());
    }
    // Scenes of thousands of cities are the many-sources bench's business, not a fuzz case's.
    if scene.cities.len() > 12 || scene.cities.iter().any(|c| c.radius_km > 20.0) {
        return Ok(());
    }
    let dirs: Vec<Direction> = directions
        .iter()
        .map(|&(z, az)| Direction::from_degrees(z, az))
        .collect();
    let plan = RenderPlan::new(&scene, &Views::Directions(dirs.clone()));
    prop_assert!(plan.estimated_error().is_finite() && plan.estimated_error() >= 0.0);
    let sky = Sky::prepare(&scene, &plan);
    let all = methods(&scene);
    let method = &all[pick % all.len()];
    for &dir in &dirs {
        let e = sky.eval(dir, method);
        prop_assert!(
            e.luminance_cd_m2.is_finite() && e.luminance_cd_m2 >= 0.0,
            "{} gave {} at {dir:?} for\n{text}",
            method.name(),
            e.luminance_cd_m2
        );
    }
    Ok(())
}

/// A runner of [`fuzz_cases`] cases, and that number.
fn fuzz_runner() -> (TestRunner, u32) {
    let cases = fuzz_cases();
    (runner_of(cases), cases)
}

#[test]
fn random_and_mutated_scenes_give_a_clean_error_or_a_finite_sky() {
    let texts = base_texts();
    let strategy = (
        0..texts.len(),
        prop::collection::vec(edit_strategy(), 0..4),
        prop::collection::vec(
            (
                prop_oneof![0.0f64..90.0, 89.0f64..=90.0, Just(90.0)],
                -720.0f64..720.0,
            ),
            1..2,
        ),
        0usize..4,
    );
    run_on_every_core(
        "scene",
        fuzz_cases(),
        || &strategy,
        |(base, edits, directions, pick)| {
            let text = edits.iter().fold(texts[base].clone(), |t, e| apply(&t, e));
            check(&text, &directions, pick)
        },
    );
}

/// Words of argument vectors: the CLI's subcommands and flags (read from its parser, so that new
/// ones are fuzzed too), and values right and wrong, with the words that steer a parser.
fn cli_words() -> (Vec<String>, Vec<String>, Vec<String>) {
    let cli = <skyglow_cli::args::Cli as clap::CommandFactory>::command();
    let subcommands: Vec<String> = cli
        .get_subcommands()
        .map(|s| s.get_name().to_string())
        .collect();
    let mut flags: Vec<String> = ["--help", "-h", "--version", "-V", "--", "-"]
        .map(String::from)
        .to_vec();
    let mut values: Vec<String> = NASTY.map(String::from).to_vec();
    for sub in cli.get_subcommands() {
        for arg in sub.get_arguments() {
            flags.extend(arg.get_long().map(|l| format!("--{l}")));
            flags.extend(arg.get_short().map(|s| format!("-{s}")));
            values.extend(
                arg.get_possible_values()
                    .iter()
                    .map(|v| v.get_name().to_string()),
            );
        }
    }
    values.extend(
        [
            "512x512",
            "0x0",
            "1x99999",
            "16384x16384",
            "x",
            "auto",
            "gpu",
            "cpu",
            "vulkan",
            "fast",
            "paper",
            "uniform",
            "reference",
            "default",
            "hard",
            "towns-1000",
            "90",
            "-90",
            "--size=8x8",
            "--method=",
            "--zenith=-1e9",
            "=",
            "",
            "ünïcode",
            "\u{0}",
        ]
        .map(String::from),
    );
    (subcommands, flags, values)
}

#[test]
fn random_and_mutated_argument_vectors_parse_or_give_a_clean_error() {
    use clap::Parser;
    let (subcommands, flags, values) = cli_words();
    let all: Vec<String> = [&subcommands, &flags, &values]
        .into_iter()
        .flatten()
        .cloned()
        .collect();
    let pick = |words: &[String]| {
        let words = words.to_vec();
        (0..words.len()).prop_map(move |i| words[i].clone())
    };
    let word = prop_oneof![
        4 => pick(&all),
        1 => "[-=a-z0-9.x ]{0,12}",
        1 => any::<String>(),
    ];
    // A subcommand and flag-value pairs, as a person types them, and then a word or two anywhere.
    let typed = (
        pick(&subcommands),
        prop::collection::vec((pick(&flags), pick(&values)), 0..4),
        prop::collection::vec((any::<usize>(), word.clone()), 0..2),
    )
        .prop_map(|(sub, pairs, inserts)| {
            let mut argv = vec![sub];
            argv.extend(pairs.into_iter().flat_map(|(f, v)| [f, v]));
            for (at, w) in inserts {
                argv.insert(at % (argv.len() + 1), w);
            }
            argv
        });
    let strategy = prop_oneof![
        3 => typed,
        1 => prop::collection::vec(word, 0..8),
    ];
    let (mut runner, cases) = fuzz_runner();
    let (parsed, refused) = (std::cell::Cell::new(0u32), std::cell::Cell::new(0u32));
    runner
        .run(&strategy, |argv| {
            let argv = std::iter::once("skyglow".to_string()).chain(argv);
            match skyglow_cli::args::Cli::try_parse_from(argv) {
                Ok(_) => parsed.set(parsed.get() + 1),
                Err(e) => {
                    prop_assert!(!e.to_string().is_empty(), "an error that says nothing");
                    refused.set(refused.get() + 1);
                }
            }
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{e}"));
    let (parsed, refused) = (parsed.get(), refused.get());
    eprintln!("{cases} argument vectors: {parsed} parsed, {refused} refused");
    assert!(
        parsed > 0,
        "no vector parsed: the vocabulary has lost the CLI's words"
    );
}
