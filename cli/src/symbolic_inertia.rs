//! `robodyn import MODEL.toml --symbolic-inertia -o out.toml`: a robodyn model file rewritten so
//! that every link's mass, centre of mass and inertia are bare symbolic parameters
//! (`<joint>_m`, `<joint>_cx`, …, `<joint>_iyz`: the URDF import's
//! [`INERTIA_PARAMETERS`]), with the
//! values the model gives them at its nominal parameters as nominal values. The model's
//! dynamics at the nominal values are unchanged; what changes is that identification can
//! estimate a full standard parameter set for every link (`identify --consistent`), where the
//! original model may fix some of them through its parametrization (a centre of mass on an
//! axis, a planar inertia). The rest of the file is kept as written (`toml_edit`).

use robodyn_codegen::expr::{Arena, Var, eval::eval_one};
use robodyn_codegen::model::urdf::{INERTIA_PARAMETERS, inertia_parameter_doc};
use robodyn_codegen::model::{Robot, scalar::lower};
use toml_edit::{Array, DocumentMut, InlineTable, Item, Value};

/// The rewritten text of the model file `text` (the file at `path`, resolved as `robot`).
pub fn rewrite(text: &str, path: &str, robot: &Robot) -> Result<String, String> {
    let nominal: Vec<f64> = robot
        .symbols
        .iter()
        .map(|s| {
            s.nominal
                .ok_or_else(|| format!("{path}: parameter `{}` has no nominal value", s.name))
        })
        .collect::<Result<_, _>>()?;
    let mut doc: DocumentMut = text.parse().map_err(|e| format!("{path}: {e}"))?;
    let mut arena = Arena::new();
    let mut value = |s: &robodyn_codegen::model::Scalar| {
        let id = lower(s, &mut arena);
        eval_one(&arena, id, &|v| match v {
            Var::Param(i) => nominal[i as usize],
            _ => f64::NAN,
        })
    };
    let mut new_params: Vec<(String, f64, String)> = Vec::new();
    let mut links = Vec::new();
    for j in &robot.joints {
        let l = &j.link;
        let values = [
            value(&l.mass),
            value(&l.com[0]),
            value(&l.com[1]),
            value(&l.com[2]),
            value(&l.inertia[0]),
            value(&l.inertia[1]),
            value(&l.inertia[2]),
            value(&l.inertia[3]),
            value(&l.inertia[4]),
            value(&l.inertia[5]),
        ];
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(format!(
                "{path}: the link of joint `{}` has a non-finite mass property ({v})",
                j.name
            ));
        }
        let names: Vec<String> = INERTIA_PARAMETERS
            .iter()
            .map(|(f, _)| format!("{}_{f}", j.name))
            .collect();
        for (k, n) in names.iter().enumerate() {
            if robot.symbols.iter().any(|s| &s.name == n) {
                return Err(format!(
                    "{path}: parameter `{n}` already exists; rename it before making the inertia symbolic"
                ));
            }
            new_params.push((
                n.clone(),
                values[k],
                inertia_parameter_doc(&j.name, None, INERTIA_PARAMETERS[k].1),
            ));
        }
        links.push(names);
    }
    let joints = doc
        .get_mut("joints")
        .and_then(Item::as_array_of_tables_mut)
        .ok_or_else(|| format!("{path}: no [[joints]] tables"))?;
    if joints.len() != links.len() {
        return Err(format!("{path}: [[joints]] and the resolved joints differ"));
    }
    for (t, names) in joints.iter_mut().zip(&links) {
        let mut link = InlineTable::new();
        link.insert("mass", Value::from(names[0].as_str()));
        let com: Array = names[1..4]
            .iter()
            .map(|n| Value::from(n.as_str()))
            .collect();
        link.insert("com", Value::Array(com));
        let mut inertia = InlineTable::new();
        for (k, key) in ["ixx", "iyy", "izz", "ixy", "ixz", "iyz"]
            .iter()
            .enumerate()
        {
            inertia.insert(*key, Value::from(names[4 + k].as_str()));
        }
        link.insert("inertia", Value::InlineTable(inertia));
        t.insert("link", Item::Value(Value::InlineTable(link)));
    }
    if doc.get("parameters").is_none() {
        doc.insert("parameters", Item::Table(toml_edit::Table::new()));
    }
    let params = doc
        .get_mut("parameters")
        .and_then(Item::as_table_mut)
        .ok_or_else(|| format!("{path}: [parameters] is not a table"))?;
    for (name, v, what) in new_params {
        let mut p = InlineTable::new();
        p.insert("nominal", Value::from(v));
        p.insert("doc", Value::from(what));
        params.insert(&name, Item::Value(Value::InlineTable(p)));
    }
    Ok(doc.to_string())
}
