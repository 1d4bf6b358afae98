//! Every configuration and description file the CLI reads (grasp trial, pick-and-place
//! scenario, controller, reflex, demonstration, correction and stability configurations,
//! catalog objects, hand descriptions), parsed and checked as the CLI does: random text never
//! panics, and a NaN or an infinity in a numeric key is refused with the crate's typed error
//! naming the key.
use std::path::Path;

use proptest::prelude::*;
use serde::de::DeserializeOwned;
use tactus_experiments::control::PickPlaceConfig;
use tactus_experiments::correction::CorrectionConfig;
use tactus_experiments::lfd::LfdConfig;
use tactus_experiments::reflex::ReflexConfig;
use tactus_grasp::controller::ControllerConfig;
use tactus_grasp::stability::StabilityParams;
use tactus_sim::{ObjectSpec, TrialConfig};

/// Parses `text` as a `T` and checks it with `check`, as `tactus`'s configuration loader does;
/// the error as text.
fn checked<T, E: std::fmt::Display>(
    text: &str,
    check: impl Fn(&T) -> Result<(), E>,
) -> Result<(), String>
where
    T: DeserializeOwned,
{
    let value: T = toml::from_str(text).map_err(|e| e.to_string())?;
    check(&value).map_err(|e| e.to_string())
}

/// Each file kind the CLI reads: its name, and its parse-and-check on a text.
type Reader = (&'static str, fn(&str) -> Result<(), String>);

const READERS: [Reader; 9] = [
    ("trial", |t| checked(t, TrialConfig::validate)),
    ("scenario", |t| checked(t, PickPlaceConfig::validate)),
    ("controller", |t| checked(t, ControllerConfig::validate)),
    ("reflex", |t| checked(t, ReflexConfig::validate)),
    ("lfd", |t| checked(t, LfdConfig::validate)),
    ("correction", |t| checked(t, CorrectionConfig::validate)),
    ("stability", |t| checked(t, StabilityParams::validate)),
    ("object", |t| {
        ObjectSpec::parse(t, Path::new("random.toml"))
            .map(drop)
            .map_err(|e| e.to_string())
    }),
    ("hand", |t| {
        tactus_sim::hands::file::parse(t, Path::new("random.toml"))
            .map(drop)
            .map_err(|e| e.to_string())
    }),
];

/// Numeric keys of each configuration, as `[section]` (empty: the top level) and key.
const NUMERIC: [(&str, &str, &str); 12] = [
    ("trial", "", "lift_height"),
    ("trial", "", "settle_time"),
    ("trial", "", "hold_time"),
    ("scenario", "", "sensor_rate_hz"),
    ("scenario", "", "placement_jitter"),
    ("controller", "table_2_1", "k_f"),
    ("controller", "table_2_1", "eps_slip"),
    ("reflex", "", "guess_sigma"),
    ("reflex", "", "jitter"),
    ("lfd", "motion", "persons"),
    ("stability", "", "object_sigma"),
    ("stability", "pose", "position_m"),
];

fn reader(name: &str) -> fn(&str) -> Result<(), String> {
    READERS.iter().find(|(n, _)| *n == name).unwrap().1
}

/// Lines of TOML-like text: keys, values, sections, noise.
fn tomlish() -> impl Strategy<Value = String> {
    let line = prop_oneof![
        "[a-z_]{1,12} = -?[0-9]{1,4}(\\.[0-9]{1,3})?",
        "[a-z_]{1,12} = \"[ -~]{0,10}\"",
        "[a-z_]{1,12} = \\[[0-9., ]{0,12}\\]",
        "\\[\\[?[a-z_.0-9]{1,12}\\]\\]?",
        "[a-z_]{1,12} = (nan|inf|-inf|true|\\{\\})",
        "[ -~]{0,20}",
    ];
    prop::collection::vec(line, 0..8).prop_map(|l| l.join("\n"))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Random text, and random TOML-like lines: every reader returns, none panics.
    #[test]
    fn readers_never_panic(text in tomlish(), raw in "\\PC{0,200}") {
        for (_, read) in READERS {
            let _ = read(&text);
            let _ = read(&raw);
        }
    }

    /// NaN and infinities in a numeric key are refused, naming the key.
    #[test]
    fn non_finite_numbers_are_refused_naming_the_key(
        at in 0usize..NUMERIC.len(),
        value in prop::sample::select(vec!["nan", "+nan", "-nan", "inf", "+inf", "-inf"]),
    ) {
        let (file, section, key) = NUMERIC[at];
        let text = if section.is_empty() {
            format!("{key} = {value}\n")
        } else {
            format!("[{section}]\n{key} = {value}\n")
        };
        match reader(file)(&text) {
            Ok(()) => prop_assert!(false, "{file}: {text:?} was accepted"),
            Err(e) => prop_assert!(e.contains(key), "{file}: {text:?}: {e}"),
        }
    }
}
