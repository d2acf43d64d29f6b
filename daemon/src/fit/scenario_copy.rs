//! Writing fitted parameters into a copy of a scenario's TOML text.
//!
//! The text is edited with `toml_edit` rather than re-serialized from the parsed scenario: a
//! scenario is a hand-written file whose comments say why a number is what it is (the
//! `factory` scene explains each obstacle and region), and re-serializing would drop every
//! comment and reorder keys. Only the fitted values change: a sensor's `loss`, a region's
//! `loss`, a model's `a` and `b`, each keeping the comment that followed it; derived regions are
//! added as a `regions = [...]` array, one inline table per line. The result is parsed and
//! validated again before it is returned.
//!
//! Numbers are rounded for reading: `beta_db` to 0.001 dB, `alpha` to 1e-4, `a` and `b` to six
//! significant digits (far below the fits' standard errors).

use thiserror::Error;
use toml_edit::{Array, DocumentMut, InlineTable, Item, TableLike, Value};

use super::channel::{FitGroup, GroupFit, SensorLayout};
use super::learning::ModelFit;
use crate::model::channel::{PathLoss, Region};
use crate::scenario::{Scenario, ScenarioError};

/// Why the fitted values cannot be written.
#[derive(Debug, Error)]
pub enum CopyError {
    /// The scenario text is not TOML.
    #[error("scenario is not valid TOML: {0}")]
    Toml(#[from] toml_edit::TomlError),
    /// The document lacks a table the fit addresses, or holds it in a form not edited here.
    #[error("{field}: {message}")]
    Layout {
        /// Dotted path, e.g. `sensors[1]`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A fitted model is not in the scenario.
    #[error("model \"{0}\" is not in the scenario's [[models]]: add it there (with its bits_per_sample) first")]
    UnknownModel(String),
    /// The edited text does not validate (a bug if it ever happens; reported rather than written).
    #[error("the fitted scenario does not validate: {0}")]
    Invalid(#[from] ScenarioError),
}

fn layout(field: impl Into<String>, message: impl Into<String>) -> CopyError {
    CopyError::Layout { field: field.into(), message: message.into() }
}

/// `x` rounded to `digits` significant digits (through its decimal form, so that 1.718 stays
/// 1.718 and does not become 1.7180000000000002).
fn significant(x: f64, digits: usize) -> f64 {
    format!("{x:.*e}", digits.saturating_sub(1)).parse().unwrap_or(x)
}

fn float(x: f64, decimals: usize) -> Value {
    Value::from(format!("{x:.decimals$}").parse::<f64>().unwrap_or(x))
}

fn loss_value(loss: PathLoss) -> Value {
    let mut t = InlineTable::new();
    t.insert("beta_db", float(10.0 * loss.beta.log10(), 3));
    t.insert("alpha", float(loss.alpha, 4));
    t.fmt();
    Value::InlineTable(t)
}

/// Sets `key` to `new`, keeping the old value's surrounding whitespace and trailing comment.
fn set_keeping_decor(table: &mut dyn TableLike, key: &str, new: Value) {
    match table.get_mut(key) {
        Some(Item::Value(old)) => {
            let decor = old.decor().clone();
            *old = new;
            *old.decor_mut() = decor;
        }
        _ => {
            table.insert(key, Item::Value(new));
        }
    }
}

fn array_element<'a>(item: &'a mut Item, index: usize, field: &str) -> Result<&'a mut dyn TableLike, CopyError> {
    if item.is_array_of_tables() {
        let aot = item.as_array_of_tables_mut().expect("checked");
        return aot.get_mut(index).map(|t| t as &mut dyn TableLike).ok_or_else(|| layout(field, "missing"));
    }
    if let Some(arr) = item.as_array_mut() {
        return arr
            .get_mut(index)
            .and_then(Value::as_inline_table_mut)
            .map(|t| t as &mut dyn TableLike)
            .ok_or_else(|| layout(field, "missing or not a table"));
    }
    Err(layout(field, "not an array of tables"))
}

fn region_value(region: &Region, loss: PathLoss) -> Value {
    let mut vertices = Array::new();
    for v in &region.vertices {
        let mut p = Array::new();
        p.push(float(v.x, 4));
        p.push(float(v.y, 4));
        vertices.push(p);
    }
    let mut t = InlineTable::new();
    t.insert("name", Value::from(region.name.as_str()));
    t.insert("vertices", Value::Array(vertices));
    t.insert("loss", loss_value(loss));
    t.insert("los", Value::from(false));
    t.fmt();
    Value::InlineTable(t).decorated("\n    ", "")
}

/// Writes every writable channel fit ([`GroupFit::writable`]) into `text`: the default group
/// into `sensors[k].loss`, a scenario region's group into `sensors[k].regions[j].loss`, and the
/// pooled shadows of a sensor without regions as new `regions` (the derived polygons of
/// `layouts[k]`, each with the fitted NLoS loss). Fits that are not writable leave the text as
/// it was.
pub fn write_channel_fit(text: &str, fits: &[GroupFit], layouts: &[SensorLayout]) -> Result<String, CopyError> {
    let mut doc: DocumentMut = text.parse()?;
    let sensors = doc.get_mut("sensors").ok_or_else(|| layout("sensors", "the scenario has no sensors"))?;
    for g in fits {
        let Some(loss) = g.writable() else { continue };
        let field = format!("sensors[{}]", g.sensor);
        let sensor = array_element(sensors, g.sensor, &field)?;
        match g.group {
            FitGroup::Default => set_keeping_decor(sensor, "loss", loss_value(loss)),
            FitGroup::Region(j) => {
                let rf = format!("{field}.regions[{j}]");
                let regions = sensor.get_mut("regions").ok_or_else(|| layout(&rf, "missing"))?;
                set_keeping_decor(array_element(regions, j, &rf)?, "loss", loss_value(loss));
            }
            FitGroup::Shadows => {
                if sensor.contains_key("regions") {
                    return Err(layout(format!("{field}.regions"), "already present; derived regions not added"));
                }
                let mut arr = Array::new();
                for r in &layouts[g.sensor].regions {
                    arr.push_formatted(region_value(r, loss));
                }
                arr.set_trailing("\n");
                arr.set_trailing_comma(true);
                sensor.insert("regions", Item::Value(Value::Array(arr)));
            }
        }
    }
    let out = doc.to_string();
    Scenario::from_toml(&out)?;
    Ok(out)
}

/// Writes every writable learning fit ([`ModelFit::writable`]) into the `[[models]]` entry of
/// the same name (`a` and `b`); a fitted model that the scenario lacks is an error.
pub fn write_learning_fit(text: &str, fits: &[ModelFit]) -> Result<String, CopyError> {
    let mut doc: DocumentMut = text.parse()?;
    for f in fits {
        let Some((a, b)) = f.writable() else { continue };
        let models = doc.get_mut("models").ok_or_else(|| CopyError::UnknownModel(f.model.clone()))?;
        let count = models.as_array_of_tables().map(|t| t.len()).or_else(|| models.as_array().map(|a| a.len()));
        let count = count.ok_or_else(|| layout("models", "not an array of tables"))?;
        let mut found = false;
        for i in 0..count {
            let m = array_element(models, i, &format!("models[{i}]"))?;
            if m.get("name").and_then(Item::as_str) == Some(f.model.as_str()) {
                set_keeping_decor(m, "a", Value::from(significant(a, 6)));
                set_keeping_decor(m, "b", Value::from(significant(b, 6)));
                found = true;
            }
        }
        if !found {
            return Err(CopyError::UnknownModel(f.model.clone()));
        }
    }
    let out = doc.to_string();
    Scenario::from_toml(&out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::learning::fit_learning;
    use crate::fit::samples::LearningResult;

    const FACTORY: &str = include_str!("../../scenarios/factory.toml");

    fn curve(model: &str, a: f64, b: f64) -> Vec<LearningResult> {
        (0..10)
            .map(|i| {
                let n = 100.0 * 2f64.powi(i);
                LearningResult { line: i as usize + 2, model: model.into(), samples: n, error: a * n.powf(-b) }
            })
            .collect()
    }

    #[test]
    fn learning_fit_edits_only_a_and_b_and_keeps_comments() {
        let text = FACTORY.replace("a = 4.55\n", "a = 4.55          # measured in March\n");
        let out = write_learning_fit(&text, &fit_learning(&curve("svm", 3.0, 0.5))).unwrap();
        assert!(out.contains("a = 3.0          # measured in March\n"), "{out}");
        assert!(out.contains("b = 0.5\n"));
        let changed: Vec<(&str, &str)> = text.lines().zip(out.lines()).filter(|(x, y)| x != y).collect();
        assert_eq!(changed.len(), 2, "{changed:?}");
        let sc = Scenario::from_toml(&out).unwrap();
        assert_eq!((sc.mission.models[1].a, sc.mission.models[1].b), (3.0, 0.5));
        assert_eq!((sc.mission.models[0].a, sc.mission.models[0].b), (1.718, 0.3781), "cnn untouched");
        assert!(matches!(
            write_learning_fit(&text, &fit_learning(&curve("rnn", 1.0, 0.3))),
            Err(CopyError::UnknownModel(m)) if m == "rnn"
        ));
    }

    #[test]
    fn significant_digits_round_through_decimals() {
        assert_eq!(significant(1.7180000000000002, 6), 1.718);
        assert_eq!(significant(0.37812345678, 4), 0.3781);
        assert_eq!(significant(4.549996, 4), 4.55);
    }
}
