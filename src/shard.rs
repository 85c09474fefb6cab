//! Deterministic splits of a batch over machines, and the check that merged shard
//! outputs cover the whole batch exactly once.
//!
//! Shard I/N holds the work items i with i mod N = I: a balanced split that needs no
//! coordination, so a scheduler's array index is enough to run one shard.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// Shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// `I/N` with 0 <= I < N.
    pub fn parse(s: &str) -> Result<Self, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("--shard '{s}': expected I/N, e.g. 0/4"))?;
        let i: usize = i
            .trim()
            .parse()
            .map_err(|_| format!("--shard '{s}': I must be an integer"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("--shard '{s}': N must be an integer"))?;
        if n == 0 || i >= n {
            return Err(format!("--shard '{s}': need 0 <= I < N"));
        }
        Ok(Self { index: i, count: n })
    }

    /// The shard's items among `len` items.
    pub fn indices(&self, len: usize) -> Vec<usize> {
        (self.index..len).step_by(self.count).collect()
    }

    /// None for the whole batch (what a merged output records).
    pub fn recorded(self) -> Option<Shard> {
        (self != Shard::ALL).then_some(self)
    }
}

/// Sort the rows of all shards by item index and check that items 0..len each occur
/// exactly once; `what` names an item in the messages ("grid index", "file").
pub fn merge_rows<T>(
    mut rows: Vec<T>,
    len: usize,
    index: impl Fn(&T) -> usize,
    what: &str,
) -> Result<Vec<T>, String> {
    rows.sort_by_key(&index);
    for (k, r) in rows.iter().enumerate() {
        let i = index(r);
        if i != k {
            return Err(if i < k {
                format!("{what} {i} occurs more than once (a shard given twice?)")
            } else {
                format!("{what} {k} is missing (a shard was not given?)")
            });
        }
    }
    if rows.len() != len {
        return Err(format!(
            "{} rows for {len} items: a shard is missing",
            rows.len()
        ));
    }
    Ok(rows)
}

/// A table as shards exchange it: pretty JSON ending in a newline. Floats are written
/// shortest-round-trip, so reading a table back gives exactly the same numbers.
pub fn table_to_json<T: Serialize>(t: &T) -> String {
    let mut s = serde_json::to_string_pretty(t).expect("the table serialises");
    s.push('\n');
    s
}

/// Read a table written by [`table_to_json`] whose `"schema"` must be `schema`;
/// `what` names the table in messages ("sweep table").
pub fn table_from_json<T: DeserializeOwned>(
    s: &str,
    schema: &str,
    what: &str,
) -> Result<T, String> {
    let v: serde_json::Value = serde_json::from_str(s).map_err(|e| format!("not a {what}: {e}"))?;
    match v.get("schema").and_then(|x| x.as_str()) {
        Some(x) if x == schema => {}
        Some(x) => return Err(format!("schema '{x}', expected '{schema}'")),
        None => return Err(format!("not a {what}: no \"schema\"")),
    }
    serde_json::from_value(v).map_err(|e| format!("not a {what}: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_items() {
        let mut all: Vec<usize> = (0..3)
            .flat_map(|i| Shard { index: i, count: 3 }.indices(10))
            .collect();
        all.sort();
        assert_eq!(all, (0..10).collect::<Vec<_>>());
        assert!(Shard::parse("3/3").is_err());
        assert!(Shard::parse("0/0").is_err());
        assert_eq!(Shard::parse("1/4"), Ok(Shard { index: 1, count: 4 }));
    }

    #[test]
    fn merge_rows_names_the_missing_and_the_repeated_item() {
        let e = merge_rows(vec![0, 2], 3, |&i| i, "file").unwrap_err();
        assert!(e.contains("file 1 is missing"), "{e}");
        let e = merge_rows(vec![0, 1, 1, 2], 3, |&i| i, "file").unwrap_err();
        assert!(e.contains("file 1 occurs more than once"), "{e}");
        let e = merge_rows(vec![0, 1], 3, |&i| i, "file").unwrap_err();
        assert!(e.contains("a shard is missing"), "{e}");
        assert_eq!(
            merge_rows(vec![2, 0, 1], 3, |&i| i, "file"),
            Ok(vec![0, 1, 2])
        );
    }
}
