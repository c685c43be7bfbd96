//! Dotted field paths into a scenario's JSON (`orientation.alpha_bar`):
//! checked, read and written. Sweeps, sensitivities and fits name the
//! scenario's fields this way.

use serde_json::Value;

/// A dotted field path: non-empty segments of letters, digits and `_`.
pub fn check_field_path(key: &str) -> Result<(), String> {
    let ok = !key.is_empty()
        && key
            .split('.')
            .all(|s| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
    if ok {
        Ok(())
    } else {
        Err(format!(
            "`{key}` is not a dotted field path such as `orientation.alpha_bar`"
        ))
    }
}

/// Write `v` at the dotted `key` of `target`, creating missing objects on the way.
pub fn set_field(target: &mut Value, key: &str, v: Value) -> Result<(), String> {
    let mut node = target;
    let mut walked = String::new();
    for segment in key.split('.') {
        let Value::Object(map) = node else {
            let at = if walked.is_empty() { "." } else { &walked };
            return Err(format!("cannot set it: `{at}` is not an object"));
        };
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(segment);
        node = map
            .entry(segment.to_owned())
            .or_insert_with(|| Value::Object(Default::default()));
    }
    *node = v;
    Ok(())
}

/// The value at the dotted `key` of `target`, if every segment exists.
pub fn get_field<'a>(target: &'a Value, key: &str) -> Option<&'a Value> {
    key.split('.')
        .try_fold(target, |node, segment| node.get(segment))
}
