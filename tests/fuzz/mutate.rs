//! Structure-aware mutations of the shipped scenario files, for property-based fuzzing of
//! the scenario parser and validator (shared by `scenarios/runner/tests/fuzz_scenarios.rs`
//! and the end-to-end `tests/e2e/fuzz.rs` through `#[path]`).
//!
//! A case is one seed file and a few edits. Tree edits act on the parsed TOML (replace a
//! value anywhere with an extreme or ill-typed one, remove a key or element, insert a
//! key); text edits act on the serialised file (truncate it, splice text in), so syntax
//! errors and their line:column reports are exercised too.

use proptest::prelude::*;
use toml::{Table, Value};

/// The seed corpus: every shipped scenario file, by name.
pub const SEEDS: &[(&str, &str)] = &[
    (
        "wide_door_open",
        include_str!("../../scenarios/suites/smoke/wide_door_open.toml"),
    ),
    (
        "narrow_door_open",
        include_str!("../../scenarios/suites/smoke/narrow_door_open.toml"),
    ),
    (
        "push_unlatched_door",
        include_str!("../../scenarios/suites/smoke/push_unlatched_door.toml"),
    ),
    (
        "laser_partly_open",
        include_str!("../../scenarios/suites/smoke/laser_partly_open.toml"),
    ),
    (
        "laser_fully_open_away",
        include_str!("../../scenarios/suites/smoke/laser_fully_open_away.toml"),
    ),
    (
        "laser_fully_open_towards",
        include_str!("../../scenarios/suites/smoke/laser_fully_open_towards.toml"),
    ),
    (
        "window_and_stairs",
        include_str!("../../scenarios/suites/camera/window_and_stairs.toml"),
    ),
    (
        "depth_partly_open",
        include_str!("../../scenarios/suites/camera/depth_partly_open.toml"),
    ),
    (
        "blocked_doorway",
        include_str!("../fixtures/blocked_doorway.toml"),
    ),
    ("camera_door", include_str!("../fixtures/camera_door.toml")),
    ("open_door", include_str!("../fixtures/open_door.toml")),
    (
        "faults_lidar_dropout",
        include_str!("../../scenarios/suites/faults/faults_lidar_dropout.toml"),
    ),
    (
        "faults_localisation_jump",
        include_str!("../../scenarios/suites/faults/faults_localisation_jump.toml"),
    ),
    (
        "faults_wheel_slip",
        include_str!("../../scenarios/suites/faults/faults_wheel_slip.toml"),
    ),
    (
        "faults_person_in_doorway",
        include_str!("../../scenarios/suites/faults/faults_person_in_doorway.toml"),
    ),
];

/// One edit. Paths are child indices taken modulo the number of children at each level,
/// so every path names some node of any tree.
#[derive(Debug, Clone)]
pub enum Edit {
    /// Change the number, string or boolean at the path keeping its type, so the file
    /// still parses and the edit reaches the validator: a float becomes `number`, or is
    /// scaled by it when `scale`; an integer is replaced by it rounded (saturating); a
    /// string by `word`; a boolean flips.
    Perturb(Vec<usize>, f64, bool, String),
    /// Replace the node at the path with a value.
    Replace(Vec<usize>, Value),
    /// Remove the node at the path from its parent.
    Remove(Vec<usize>),
    /// Insert `key = value` into the table at (or above) the path.
    Insert(Vec<usize>, String, Value),
    /// Cut the text at a fraction of its length (per mille).
    Truncate(u16),
    /// Insert text at a fraction of its length (per mille).
    Splice(u16, String),
}

/// A fuzz case: a seed file and the edits applied to it in order.
#[derive(Debug, Clone)]
pub struct Case {
    /// Index into [`SEEDS`].
    pub seed: usize,
    /// Edits, tree edits first in the order given, then text edits.
    pub edits: Vec<Edit>,
}

impl Case {
    /// The mutated file text.
    pub fn text(&self) -> String {
        let (_, source) = SEEDS[self.seed % SEEDS.len()];
        let mut root: Table = toml::from_str(source).unwrap_or_default();
        for edit in &self.edits {
            edit_tree(&mut root, edit);
        }
        let mut text = toml::to_string(&root).unwrap_or_default();
        for edit in &self.edits {
            edit_text(&mut text, edit);
        }
        text
    }
}

/// Scenario keys and words, so that inserted keys and strings often mean something.
const WORDS: &[&str] = &[
    "uniform",
    "normal",
    "one_of",
    "mean",
    "std",
    "min",
    "max",
    "x_m",
    "y_m",
    "yaw_deg",
    "trials",
    "seed",
    "pipelines",
    "time_limit_s",
    "preset",
    "hinge",
    "lock",
    "direction",
    "state",
    "angle_deg",
    "points",
    "thickness_m",
    "closed",
    "door",
    "goal",
    "goal_radius_m",
    "camera",
    "tilt_deg",
    "pan_deg",
    "obstacles",
    "stairs",
    "windows",
    "left",
    "right",
    "closed",
    "fully_open",
    "partly_open",
    "laser",
    "oracle",
    "depth",
    "dead-reckoning",
    "nomad200",
    "public_wide",
    "kinect_v1",
    "D1",
    "",
    "ß\u{0}\u{202e}",
    "nan",
    "inf",
];

fn word() -> impl Strategy<Value = String> {
    prop::sample::select(WORDS).prop_map(str::to_string)
}

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::sample::select(
            &[
                0.0,
                -0.0,
                -1.0,
                1e-12,
                1e6,
                1e308,
                -1e308,
                f64::MIN_POSITIVE,
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ][..]
        ),
        -10.0..10.0_f64,
        -1e4..1e4_f64,
    ]
}

fn leaf() -> impl Strategy<Value = Value> {
    prop_oneof![
        number().prop_map(Value::Float),
        prop_oneof![
            Just(i64::MIN),
            Just(i64::MAX),
            Just(-1_i64),
            Just(0_i64),
            -5..5_i64,
            0..100_000_i64
        ]
        .prop_map(Value::Integer),
        any::<bool>().prop_map(Value::Boolean),
        word().prop_map(Value::String),
        prop::collection::vec(number().prop_map(Value::Float), 0..5).prop_map(Value::Array),
    ]
}

/// Any TOML value: leaves, and arrays and tables of them a few levels deep.
pub fn value() -> impl Strategy<Value = Value> {
    leaf().prop_recursive(3, 16, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::Array),
            prop::collection::btree_map(word(), inner, 0..4)
                .prop_map(|m| Value::Table(m.into_iter().collect())),
        ]
    })
}

fn path() -> impl Strategy<Value = Vec<usize>> {
    prop::collection::vec(any::<usize>(), 1..5)
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        8 => (path(), number(), any::<bool>(), word())
            .prop_map(|(p, x, scale, w)| Edit::Perturb(p, x, scale, w)),
        2 => (path(), value()).prop_map(|(p, v)| Edit::Replace(p, v)),
        2 => path().prop_map(Edit::Remove),
        1 => (path(), word(), value()).prop_map(|(p, k, v)| Edit::Insert(p, k, v)),
        1 => (0..1000_u16).prop_map(Edit::Truncate),
        1 => (0..1000_u16, prop_oneof![
            Just("=".to_string()),
            Just("[".to_string()),
            Just("\"".to_string()),
            Just("\n[[doors]]\n".to_string()),
            Just("\u{0}".to_string()),
            word(),
        ]).prop_map(|(at, s)| Edit::Splice(at, s)),
    ]
}

/// Fuzz cases: a seed and one to three edits.
pub fn case() -> impl Strategy<Value = Case> {
    (0..SEEDS.len(), prop::collection::vec(edit(), 1..4))
        .prop_map(|(seed, edits)| Case { seed, edits })
}

/// A byte position at `per_mille` of `text`, moved back to a character boundary.
fn position(text: &str, per_mille: u16) -> usize {
    let mut at = text.len() * usize::from(per_mille) / 1000;
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

fn edit_text(text: &mut String, edit: &Edit) {
    match edit {
        Edit::Truncate(at) => text.truncate(position(text, *at)),
        Edit::Splice(at, s) => text.insert_str(position(text, *at), s),
        _ => {}
    }
}

fn perturb(v: &mut Value, x: f64, scale: bool, word: &str) {
    match v {
        Value::Float(f) if scale => *f *= x,
        Value::Float(f) => *f = x,
        // `as` saturates and maps NaN to 0, which is what a fuzzer wants here.
        Value::Integer(i) => *i = x.round() as i64,
        Value::String(s) => *s = word.to_string(),
        Value::Boolean(b) => *b = !*b,
        _ => {}
    }
}

fn edit_tree(root: &mut Table, edit: &Edit) {
    match edit {
        Edit::Perturb(path, x, scale, w) => {
            if let Some(slot) = node(root, path) {
                perturb(slot, *x, *scale, w);
            }
        }
        Edit::Replace(path, v) => {
            if let Some(slot) = node(root, path) {
                *slot = v.clone();
            }
        }
        Edit::Remove(path) => remove(root, path),
        Edit::Insert(path, key, v) => {
            let table = match path.split_last().and_then(|(_, up)| node(root, up)) {
                Some(Value::Table(t)) => t,
                _ => root,
            };
            table.insert(key.clone(), v.clone());
        }
        Edit::Truncate(_) | Edit::Splice(..) => {}
    }
}

/// The `i`-th child of a table or array, `i` taken modulo the number of children.
fn child(v: &mut Value, i: usize) -> Option<&mut Value> {
    match v {
        Value::Table(t) if !t.is_empty() => {
            let n = t.len();
            t.iter_mut().nth(i % n).map(|(_, v)| v)
        }
        Value::Array(a) if !a.is_empty() => {
            let n = a.len();
            a.get_mut(i % n)
        }
        _ => None,
    }
}

/// The node at `path`: descends while there are children, so it stops early at a leaf.
fn node<'a>(root: &'a mut Table, path: &[usize]) -> Option<&'a mut Value> {
    let (first, rest) = path.split_first()?;
    let n = root.len();
    let mut v = root.iter_mut().nth(first % n.max(1)).map(|(_, v)| v)?;
    for &i in rest {
        let has_children = matches!(&*v, Value::Table(t) if !t.is_empty())
            || matches!(&*v, Value::Array(a) if !a.is_empty());
        if !has_children {
            break;
        }
        v = child(v, i)?;
    }
    Some(v)
}

fn remove(root: &mut Table, path: &[usize]) {
    let Some((last, up)) = path.split_last() else {
        return;
    };
    let parent = if up.is_empty() { None } else { node(root, up) };
    match parent {
        Some(Value::Table(t)) if !t.is_empty() => {
            let n = t.len();
            if let Some(k) = t.keys().nth(last % n).cloned() {
                t.remove(&k);
            }
        }
        Some(Value::Array(a)) if !a.is_empty() => {
            let n = a.len();
            a.remove(last % n);
        }
        Some(_) => {}
        None => {
            if let Some(k) = root.keys().nth(last % root.len().max(1)).cloned() {
                root.remove(&k);
            }
        }
    }
}
