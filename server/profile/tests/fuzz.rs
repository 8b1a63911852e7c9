//! The profile parser and validator under random edits of the default profile: they never
//! panic, a non-finite number anywhere is refused naming its key, an unknown key is refused
//! naming it, and a profile they accept builds a controller and a plant.

use feedtrack_profile::Profile;
use proptest::prelude::*;
use toml_edit::{DocumentMut, Item, Value};

const DEFAULT: &str = include_str!("../../profiles/sim-50m.toml");

/// Every leaf key of the default profile as its dotted path, in document order.
fn leaf_paths() -> Vec<Vec<String>> {
    fn walk(table: &dyn toml_edit::TableLike, prefix: &[String], out: &mut Vec<Vec<String>>) {
        for (key, item) in table.iter() {
            let mut path = prefix.to_vec();
            path.push(key.to_string());
            match item {
                Item::Table(t) => walk(t, &path, out),
                Item::Value(Value::InlineTable(t)) => walk(t, &path, out),
                Item::Value(_) => out.push(path),
                _ => {}
            }
        }
    }
    let doc: DocumentMut = DEFAULT.parse().unwrap();
    let mut out = Vec::new();
    walk(doc.as_table(), &[], &mut out);
    out
}

#[derive(Debug, Clone)]
enum Edit {
    Number(f64),
    Integer(i64),
    Text(String),
    Flag(bool),
    Delete,
    UnknownKey,
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => prop_oneof![
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(0.0),
            Just(-0.0),
            Just(1e300),
            Just(-1e300),
            -1e6..1e6f64,
            -2.0..2.0f64,
        ]
        .prop_map(Edit::Number),
        1 => any::<i64>().prop_map(Edit::Integer),
        1 => "[a-z0-9 _-]{0,12}".prop_map(Edit::Text),
        1 => any::<bool>().prop_map(Edit::Flag),
        1 => Just(Edit::Delete),
        1 => Just(Edit::UnknownKey),
    ]
}

fn set(doc: &mut DocumentMut, path: &[String], value: Option<Value>) {
    let (leaf, parents) = path.split_last().unwrap();
    let mut table: &mut dyn toml_edit::TableLike = doc.as_table_mut();
    for p in parents {
        table = table.get_mut(p).unwrap().as_table_like_mut().unwrap();
    }
    match value {
        Some(v) => {
            table.insert(leaf, Item::Value(v));
        }
        None => {
            table.remove(leaf);
        }
    }
}

/// What the parser and validator make of `text`, as `serve` would judge it: `Ok` when
/// the profile would run.
fn judge(text: &str) -> Result<(), String> {
    let profile = Profile::parse(text).map_err(|e| format!("{e:#}"))?;
    let problems = profile.problems();
    if !problems.is_empty() {
        return Err(problems
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join("; "));
    }
    profile
        .controller_config()
        .map_err(|e| format!("validated but refused by the controller: {e:#}"))?;
    profile
        .plant_config()
        .map_err(|e| format!("validated but refused by the plant: {e:#}"))?;
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 600,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn an_unknown_key_anywhere_is_refused_by_name(index in any::<prop::sample::Index>()) {
        let mut path = index.get(&leaf_paths()).clone();
        *path.last_mut().unwrap() = "not_a_key_mm".to_string();
        let mut doc: DocumentMut = DEFAULT.parse().unwrap();
        set(&mut doc, &path, Some(Value::from(1.0)));
        let message = judge(&doc.to_string()).expect_err("an unknown key is refused");
        prop_assert!(message.contains("not_a_key_mm"), "{message}");
    }

    #[test]
    fn random_edits_of_the_default_profile_are_judged_clearly(
        edits in prop::collection::vec((any::<prop::sample::Index>(), edit()), 1..4)
    ) {
        let paths = leaf_paths();
        let mut doc: DocumentMut = DEFAULT.parse().unwrap();
        let mut non_finite = Vec::new();
        let mut unknown = Vec::new();
        for (index, e) in &edits {
            let path = index.get(&paths);
            let value = match e {
                Edit::Number(x) => {
                    if !x.is_finite() && doc_has(&doc, path) {
                        non_finite.push(path.join("."));
                    }
                    Some(Value::from(*x))
                }
                Edit::Integer(i) => Some(Value::from(*i)),
                Edit::Text(s) => Some(Value::from(s.as_str())),
                Edit::Flag(b) => Some(Value::from(*b)),
                Edit::Delete => None,
                Edit::UnknownKey => {
                    let mut extra = path.clone();
                    *extra.last_mut().unwrap() = "not_a_key_mm".to_string();
                    unknown.push(extra.clone());
                    set(&mut doc, &extra, Some(Value::from(1.0)));
                    continue;
                }
            };
            set(&mut doc, path, value);
        }
        let text = doc.to_string();
        // Only what is still non-finite at the end: a later edit may replace one.
        non_finite.retain(|key| number_at(&doc, key).is_some_and(|x| !x.is_finite()));
        match judge(&text) {
            Ok(()) => {
                prop_assert!(non_finite.is_empty(), "accepted a non-finite {non_finite:?}");
                prop_assert!(unknown.is_empty(), "accepted an unknown key {unknown:?}");
            }
            Err(message) => prop_assert!(!message.trim().is_empty()),
        }
        // A non-finite number that is still in the profile is refused by its own key
        // (a later edit may have replaced it, or a structural error come first).
        for key in &non_finite {
            if let Ok(profile) = Profile::parse(&text) {
                let problems = profile.problems();
                let still_there = text
                    .parse::<DocumentMut>()
                    .ok()
                    .and_then(|d| number_at(&d, key))
                    .is_some_and(|x| !x.is_finite());
                if still_there {
                    prop_assert!(
                        problems.iter().any(|p| p.path == *key),
                        "{key} = non-finite not named among {problems:?}"
                    );
                }
            }
        }
    }
}

fn doc_has(doc: &DocumentMut, path: &[String]) -> bool {
    let mut item = doc.as_item();
    for p in path {
        match item.get(p) {
            Some(i) => item = i,
            None => return false,
        }
    }
    true
}

fn number_at(doc: &DocumentMut, dotted: &str) -> Option<f64> {
    let mut item = doc.as_item();
    for p in dotted.split('.') {
        item = item.get(p)?;
    }
    item.as_float()
}

#[test]
fn the_default_profile_is_judged_runnable() {
    assert_eq!(judge(DEFAULT), Ok(()));
    assert!(leaf_paths().len() > 80, "{} keys", leaf_paths().len());
}
