//! The `key=value,key=value` form of the options that set a few named
//! numbers (`--failures robot=0.002,connection=0.01`, `--weights
//! move=1,detach=2`), parsed one way for all of them.

/// Splits `s` into its `key=value` parts, each key one of `keys`; parts may
/// be left out, and empty parts are skipped. `form` says what a part looks
/// like and `kind` what a key names, for the errors.
pub fn split<'a>(s: &'a str, form: &str, kind: &str, keys: &[&str]) -> Result<Vec<(&'a str, &'a str)>, String> {
    let mut out = Vec::new();
    for part in s.split(',').filter(|p| !p.trim().is_empty()) {
        let (k, v) = part.split_once('=').ok_or_else(|| format!("`{part}`: expected {form}"))?;
        let k = k.trim();
        if !keys.contains(&k) {
            return Err(format!("unknown {kind} `{k}` ({})", keys.join(", ")));
        }
        out.push((k, v.trim()));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_are_split_checked_and_trimmed() {
        let keys = ["a", "b"];
        assert_eq!(split(" a = 1 ,, b=2", "K=V", "key", &keys).unwrap(), vec![("a", "1"), ("b", "2")]);
        assert_eq!(split("", "K=V", "key", &keys).unwrap(), vec![]);
        assert_eq!(split("a", "K=V", "key", &keys).unwrap_err(), "`a`: expected K=V");
        assert_eq!(split("c=1", "K=V", "key", &keys).unwrap_err(), "unknown key `c` (a, b)");
    }
}
