//! Writing tuned gains back into a profile file: only the gain keys change, every
//! comment, blank line and the order of the rest stay as the file had them
//! (`toml_edit`). The edited text is loaded and validated like any profile before it
//! replaces the file, through a temporary file and a rename, so a reader sees the old
//! file or the new one, never half of one.

use std::path::Path;

use toml_edit::{Array, DocumentMut, InlineTable, Item, Value};

use super::keys::{Checker, Keys, rule_of};
use super::{
    GainsSection, InitialGains, PredictorSection, Problem, Profile, SimActuatorsSection,
    SupervisorSection, gains_within_clamps,
};

/// The keys a save writes, in the profile's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainKeys {
    /// `supervisor.enabled`.
    pub enabled: bool,
    /// `supervisor.gamma_per_s`, 1/s.
    pub gamma_per_s: f64,
    /// `supervisor.initial`, legs 1–6: written as one table when all six are equal,
    /// else as an array of six.
    pub initial: [GainsSection; 6],
    /// `supervisor.min`.
    pub min: GainsSection,
    /// `supervisor.max`.
    pub max: GainsSection,
    /// `predictor.length_delta_m_s2`.
    pub length_delta_m_s2: f64,
    /// `predictor.rate_delta_m_s3`.
    pub rate_delta_m_s3: f64,
    /// `sim.actuators.kp`, `ki`, `kd` of legs 1–6 (written when the file has a
    /// `[sim.actuators]` table; hardware drives keep their own).
    pub executive: [[f64; 3]; 6],
}

impl GainKeys {
    /// Every problem of these keys by the profile's own rules (each key's rule in its
    /// section, the clamps in order, each leg's initial gains within them), named by
    /// their profile key paths: `supervisor.initial[k].kp`, `sim.actuators.kd[k]`, …
    /// `PUT /gains` checks with these, so a set it takes is one a save can write.
    pub fn problems(&self) -> Vec<Problem> {
        let mut p = Checker::default();
        let supervisor = |key| rule_of(SupervisorSection::RULES, key);
        let predictor = |key| rule_of(PredictorSection::RULES, key);
        supervisor("gamma_per_s").check("supervisor.gamma_per_s", self.gamma_per_s, &mut p);
        self.initial
            .check_keys("supervisor.initial", supervisor("initial"), &mut p);
        self.min
            .check_keys("supervisor.min", supervisor("min"), &mut p);
        self.max
            .check_keys("supervisor.max", supervisor("max"), &mut p);
        gains_within_clamps(
            &self.initial,
            &self.min,
            &self.max,
            |k| format!("supervisor.initial[{k}]"),
            &mut p,
        );
        predictor("length_delta_m_s2").check(
            "predictor.length_delta_m_s2",
            self.length_delta_m_s2,
            &mut p,
        );
        predictor("rate_delta_m_s3").check(
            "predictor.rate_delta_m_s3",
            self.rate_delta_m_s3,
            &mut p,
        );
        for (k, gains) in self.executive.iter().enumerate() {
            for (key, v) in ["kp", "ki", "kd"].into_iter().zip(gains) {
                rule_of(SimActuatorsSection::RULES, key).check(
                    &format!("sim.actuators.{key}[{k}]"),
                    *v,
                    &mut p,
                );
            }
        }
        p.problems
    }
}

/// Why a save did not happen. The file is unchanged.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SaveError {
    /// The file cannot be read, parsed or written.
    #[error("{0}")]
    File(String),
    /// The edited profile does not load or validate.
    #[error("{0}")]
    Invalid(String),
}

/// Writes `keys` into the profile file at `path`, keeping everything else.
pub fn save_gains(path: &Path, keys: &GainKeys) -> Result<(), SaveError> {
    let file = |what: &str, e: &dyn std::fmt::Display| {
        SaveError::File(format!("{what} {}: {e}", path.display()))
    };
    let text = std::fs::read_to_string(path).map_err(|e| file("cannot read", &e))?;
    let edited = edit_gains(&text, keys).map_err(|e| file("cannot edit", &e))?;
    let profile = Profile::parse(&edited).map_err(|e| SaveError::Invalid(format!("{e:#}")))?;
    if let Some(p) = profile.problems().first() {
        return Err(SaveError::Invalid(p.to_string()));
    }
    if !holds(&profile, keys) {
        return Err(SaveError::Invalid(
            "the edited file does not read back the gains written".into(),
        ));
    }
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    let dir = dir.unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "profile".into());
    let tmp = dir.join(format!(".{name}.saving-{}", std::process::id()));
    let write = || -> std::io::Result<()> {
        use std::io::Write;
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(edited.as_bytes())?;
        f.sync_all()?;
        if let Ok(meta) = std::fs::metadata(path) {
            std::fs::set_permissions(&tmp, meta.permissions())?;
        }
        std::fs::rename(&tmp, path)
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        file("cannot write", &e)
    })
}

/// `text` with the gain keys replaced.
pub fn edit_gains(text: &str, keys: &GainKeys) -> Result<String, String> {
    let mut doc: DocumentMut = text.parse().map_err(|e| format!("{e}"))?;
    let sup = table(doc.as_table_mut(), "supervisor")?;
    set(sup, "enabled", Value::from(keys.enabled))?;
    set(sup, "gamma_per_s", Value::from(keys.gamma_per_s))?;
    let initial = if keys.initial.iter().all(|g| *g == keys.initial[0]) {
        Value::InlineTable(gains_table(&keys.initial[0]))
    } else {
        let mut a = Array::new();
        for g in &keys.initial {
            let mut v = Value::InlineTable(gains_table(g));
            v.decor_mut().set_prefix("\n  ");
            a.push_formatted(v);
        }
        a.set_trailing("\n");
        a.set_trailing_comma(true);
        Value::Array(a)
    };
    set(sup, "initial", initial)?;
    set(sup, "min", Value::InlineTable(gains_table(&keys.min)))?;
    set(sup, "max", Value::InlineTable(gains_table(&keys.max)))?;
    let pr = table(doc.as_table_mut(), "predictor")?;
    set(pr, "length_delta_m_s2", Value::from(keys.length_delta_m_s2))?;
    set(pr, "rate_delta_m_s3", Value::from(keys.rate_delta_m_s3))?;
    let actuators = doc
        .get_mut("sim")
        .and_then(Item::as_table_like_mut)
        .and_then(|t| t.get_mut("actuators"))
        .and_then(Item::as_table_like_mut);
    if let Some(a) = actuators {
        for (i, key) in ["kp", "ki", "kd"].into_iter().enumerate() {
            let values: Array = keys.executive.iter().map(|e| e[i]).collect();
            let item = a
                .get_mut(key)
                .ok_or_else(|| format!("sim.actuators.{key} is missing"))?;
            replace_value(item, Value::Array(values), &format!("sim.actuators.{key}"))?;
        }
    }
    Ok(doc.to_string())
}

fn table<'a>(
    root: &'a mut toml_edit::Table,
    name: &str,
) -> Result<&'a mut dyn toml_edit::TableLike, String> {
    root.get_mut(name)
        .and_then(Item::as_table_like_mut)
        .ok_or_else(|| format!("no [{name}] table"))
}

fn set(t: &mut dyn toml_edit::TableLike, key: &str, value: Value) -> Result<(), String> {
    let item = t
        .get_mut(key)
        .ok_or_else(|| format!("key {key} is missing"))?;
    replace_value(item, value, key)
}

/// Replaces a value, keeping the spaces and comment around it; a gains table written
/// as a `[section]` of its own keeps that form.
fn replace_value(item: &mut Item, mut value: Value, key: &str) -> Result<(), String> {
    match item {
        Item::Value(old) => {
            *value.decor_mut() = old.decor().clone();
            *old = value;
            Ok(())
        }
        Item::Table(t) => match value {
            Value::InlineTable(new) => {
                for (k, v) in new.iter() {
                    let slot = t
                        .get_mut(k)
                        .ok_or_else(|| format!("{key}.{k} is missing"))?;
                    replace_value(slot, v.clone(), &format!("{key}.{k}"))?;
                }
                Ok(())
            }
            other => {
                *item = Item::Value(other);
                Ok(())
            }
        },
        _ => {
            *item = Item::Value(value);
            Ok(())
        }
    }
}

fn gains_table(g: &GainsSection) -> InlineTable {
    let mut t = InlineTable::new();
    t.insert("kp", Value::from(g.kp));
    t.insert("ki_per_s", Value::from(g.ki_per_s));
    t.insert("kd_s", Value::from(g.kd_s));
    t.fmt();
    t
}

/// Whether `profile` holds `keys`.
fn holds(profile: &Profile, keys: &GainKeys) -> bool {
    let s = &profile.supervisor;
    let initial = match s.initial {
        InitialGains::All(g) => [g; 6],
        InitialGains::PerLeg(g) => g,
    };
    let executive_ok = profile.sim.as_ref().is_none_or(|sim| {
        let a = &sim.actuators;
        (0..6).all(|k| [a.kp[k], a.ki[k], a.kd[k]] == keys.executive[k])
    });
    s.enabled == keys.enabled
        && s.gamma_per_s == keys.gamma_per_s
        && initial == keys.initial
        && s.min == keys.min
        && s.max == keys.max
        && profile.predictor.length_delta_m_s2 == keys.length_delta_m_s2
        && profile.predictor.rate_delta_m_s3 == keys.rate_delta_m_s3
        && executive_ok
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DEFAULT_PROFILE_TOML;

    fn keys_of(p: &Profile) -> GainKeys {
        let a = &p.sim.as_ref().unwrap().actuators;
        GainKeys {
            enabled: p.supervisor.enabled,
            gamma_per_s: p.supervisor.gamma_per_s,
            initial: p.supervisor.initial.per_leg(),
            min: p.supervisor.min,
            max: p.supervisor.max,
            length_delta_m_s2: p.predictor.length_delta_m_s2,
            rate_delta_m_s3: p.predictor.rate_delta_m_s3,
            executive: std::array::from_fn(|k| [a.kp[k], a.ki[k], a.kd[k]]),
        }
    }

    /// The paths of the problems the keys have on their own, and of those the shipped
    /// profile has once a save wrote them into it (a bad number is refused before the
    /// file's cross-checks run, so the profile may say less, never something else).
    fn both_ways(keys: &GainKeys) -> (Vec<String>, Vec<String>) {
        let alone = keys.problems().into_iter().map(|x| x.path).collect();
        let edited = edit_gains(DEFAULT_PROFILE_TOML, keys).unwrap();
        let in_file = Profile::parse(&edited)
            .unwrap()
            .problems()
            .into_iter()
            .map(|x| x.path)
            .collect();
        (alone, in_file)
    }

    #[test]
    fn live_gains_are_checked_by_the_profiles_own_rules() {
        let good = keys_of(&Profile::default_sim());
        assert!(good.problems().is_empty(), "{:?}", good.problems());
        type Change = fn(&mut GainKeys);
        let cases: [(&str, Change); 9] = [
            ("supervisor.gamma_per_s", |k| k.gamma_per_s = -0.1),
            ("supervisor.initial[3].ki_per_s", |k| {
                k.initial[3].ki_per_s = -1.0
            }),
            ("supervisor.initial[5].kp", |k| k.initial[5].kp = 7.0),
            ("supervisor.min.kp", |k| k.min.kp = 2.0),
            ("supervisor.max.kd_s", |k| k.max.kd_s = f64::NAN),
            ("predictor.length_delta_m_s2", |k| k.length_delta_m_s2 = 0.0),
            ("predictor.rate_delta_m_s3", |k| {
                k.rate_delta_m_s3 = f64::INFINITY
            }),
            ("sim.actuators.kp[2]", |k| k.executive[2][0] = 0.0),
            ("sim.actuators.kd[0]", |k| k.executive[0][2] = -5.0),
        ];
        for (path, change) in cases {
            let mut keys = good;
            change(&mut keys);
            let (alone, in_file) = both_ways(&keys);
            assert_eq!(alone, [path], "alone");
            assert!(
                in_file.contains(&path.to_string()),
                "{path}: the file says {in_file:?}"
            );
            assert!(
                in_file.iter().all(|x| alone.contains(x)),
                "{path}: the file says {in_file:?}"
            );
        }
    }

    #[test]
    fn the_same_gains_leave_the_file_as_it_was() {
        let keys = keys_of(&Profile::default_sim());
        assert_eq!(
            edit_gains(DEFAULT_PROFILE_TOML, &keys).unwrap(),
            DEFAULT_PROFILE_TOML
        );
    }

    #[test]
    fn only_the_gain_keys_change_and_the_comments_stay() {
        let mut keys = keys_of(&Profile::default_sim());
        keys.gamma_per_s = 0.25;
        keys.initial[2].kp = 0.45;
        keys.max.kd_s = 0.01;
        keys.rate_delta_m_s3 = 300.0;
        keys.executive[5][0] = 45.0;
        let edited = edit_gains(DEFAULT_PROFILE_TOML, &keys).unwrap();
        let p = Profile::parse(&edited).unwrap();
        assert!(p.problems().is_empty(), "{:?}", p.problems());
        assert!(holds(&p, &keys));
        assert!(
            edited.contains("max = { kp = 1.0, ki_per_s = 30.0, kd_s = 0.01 }   # K_D held at 0")
        );
        assert!(edited.contains("gamma_per_s = 0.25\n"));
        assert!(edited.contains("rate_delta_m_s3 = 300.0           # speed factor"));
        // Every line that held no gain is still there, in order.
        let gain_line = |l: &str| {
            ["gamma_per_s", "initial", "max =", "rate_delta", "kp = ["]
                .iter()
                .any(|k| l.trim_start().starts_with(k))
                || l.trim_start().starts_with("{ kp")
                || l.trim() == "]"
        };
        let before: Vec<&str> = DEFAULT_PROFILE_TOML
            .lines()
            .filter(|l| !gain_line(l))
            .collect();
        let after: Vec<&str> = edited.lines().filter(|l| !gain_line(l)).collect();
        assert_eq!(before, after);
    }

    #[test]
    fn a_refused_edit_leaves_the_file_alone() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.toml");
        std::fs::write(&path, DEFAULT_PROFILE_TOML).unwrap();
        let mut keys = keys_of(&Profile::default_sim());
        keys.initial[0].kp = 7.0; // above max.kp
        assert!(matches!(
            save_gains(&path, &keys),
            Err(SaveError::Invalid(_))
        ));
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            DEFAULT_PROFILE_TOML
        );
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary left"
        );
        keys.initial[0].kp = 0.7;
        save_gains(&path, &keys).unwrap();
        let p = Profile::load(&path).unwrap();
        assert_eq!(p.supervisor.initial.per_leg()[0].kp, 0.7);
        assert_eq!(p.supervisor.initial.per_leg()[1].kp, 0.3);
        assert!(matches!(
            save_gains(&dir.path().join("missing.toml"), &keys),
            Err(SaveError::File(_))
        ));
    }
}
