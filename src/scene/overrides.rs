//! `--set key.path=value`: changes one value of a scene before it is checked,
//! the same way a parameter study or the app changes it.

use toml::{Table, Value};

use super::key::{KeyPath, Segment};

/// Applies `assignment` (`simulation.dt=1e-6`, `materials[0].poisson=0.3`) to
/// `table`, returning the key it set. The value is read as TOML (numbers,
/// booleans, arrays, inline tables); anything that is not TOML is a string.
pub fn apply(table: &mut Table, assignment: &str) -> Result<KeyPath, String> {
    let (key, value) = assignment
        .split_once('=')
        .ok_or_else(|| format!("--set {assignment}: expected KEY=VALUE"))?;
    let path = KeyPath::parse(key.trim()).map_err(|e| format!("--set {assignment}: {e}"))?;
    let value = parse_value(value.trim());
    let mut slot = Slot::Table(table);
    let last = path.0.len() - 1;
    for (i, seg) in path.0.iter().enumerate() {
        let here = KeyPath(path.0[..i].to_vec());
        slot = match (slot, seg) {
            (Slot::Table(t), Segment::Key(k)) if i == last => {
                t.insert(k.clone(), value);
                return Ok(path);
            }
            (Slot::Table(t), Segment::Key(k)) => Slot::Value(
                t.entry(k.clone())
                    .or_insert_with(|| Value::Table(Table::new())),
            ),
            (Slot::Value(Value::Array(a)), Segment::Index(n)) => {
                let len = a.len();
                let item = a.get_mut(*n).ok_or_else(|| {
                    format!(
                        "--set {assignment}: {here} has {len} entries, so index {n} does not exist"
                    )
                })?;
                if i == last {
                    *item = value;
                    return Ok(path);
                }
                Slot::Value(item)
            }
            (Slot::Value(Value::Table(t)), Segment::Key(k)) if i == last => {
                t.insert(k.clone(), value);
                return Ok(path);
            }
            (Slot::Value(Value::Table(t)), Segment::Key(k)) => Slot::Value(
                t.entry(k.clone())
                    .or_insert_with(|| Value::Table(Table::new())),
            ),
            (_, _) => {
                return Err(format!(
                    "--set {assignment}: {here} is not a {} in this scene",
                    match seg {
                        Segment::Key(_) => "table",
                        Segment::Index(_) => "list",
                    }
                ))
            }
        };
    }
    unreachable!("the last segment returns")
}

enum Slot<'a> {
    Table(&'a mut Table),
    Value(&'a mut Value),
}

fn parse_value(text: &str) -> Value {
    format!("v = {text}")
        .parse::<Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(text.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_nested_values_and_refuses_missing_entries() {
        let mut t: Table = "[simulation]\ndt = 1e-6\n[[materials]]\nname = \"a\"\n"
            .parse()
            .unwrap();
        apply(&mut t, "simulation.dt=2e-6").unwrap();
        apply(&mut t, "materials[0].name=granite").unwrap();
        apply(&mut t, "output.dir = \"x y\"").unwrap();
        assert_eq!(t["simulation"]["dt"].as_float(), Some(2e-6));
        assert_eq!(t["materials"][0]["name"].as_str(), Some("granite"));
        assert_eq!(t["output"]["dir"].as_str(), Some("x y"));
        let e = apply(&mut t, "materials[3].name=x").unwrap_err();
        assert!(e.contains("has 1 entries"), "{e}");
        assert!(apply(&mut t, "simulation.dt.x=1").is_err());
        assert!(apply(&mut t, "novalue").is_err());
    }
}
