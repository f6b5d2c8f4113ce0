//! What every merge of part documents shares (diagram, map, basin, calibration, Monte
//! Carlo): the hash of a text, the content hash of a part's
//! results, and the bookkeeping "each part `K/N` once, none missing, each holding exactly its
//! items in order".
//!
//! The content hash (`results_hash` in every part document) is FNV-1a (64 bit) of the JSON
//! text of what the part computed, so a document whose values were edited by hand (or damaged
//! in transit) without recomputing the hash is refused by `merge`. It is a checksum,
//! not a signature: whoever edits a value and recomputes the hash gets past it.

use super::Shard;
use serde::Serialize;

/// FNV-1a (64 bit) of `text`, as 16 hex digits: the one hash of the documents' study and
/// content hashes.
pub fn fnv1a_hex(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The content hash of a part's results: [`fnv1a_hex`] of the JSON text of `(shard, items)`
/// (serde's field order; JSON numbers round-trip exactly, so the hash recomputed from a parsed
/// document equals the one written).
pub fn results_hash<T: Serialize + ?Sized>(shard: Shard, items: &T) -> String {
    fnv1a_hex(&serde_json::to_string(&(shard, items)).unwrap_or_default())
}

/// `vibroimpact <version>`: the `program` field of the part documents.
pub fn program() -> String {
    format!("vibroimpact {}", env!("CARGO_PKG_VERSION"))
}

/// The header fields of a part document.
#[derive(Debug, Clone, Copy)]
pub struct Header<'a> {
    /// Its `format`.
    pub format: &'a str,
    /// Its `version`.
    pub version: u32,
    /// Its `program`.
    pub program: &'a str,
    /// Its `study_hash`.
    pub study_hash: &'a str,
}

/// Why a merge refuses a part document: what the document should have been. The caller
/// raises it as the allowed range of a bad-input error that names the file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{expected}")]
pub struct Refusal {
    /// What was expected of the document.
    pub expected: String,
}

impl Refusal {
    /// The refusal that expected `what`.
    pub fn expected(what: String) -> Refusal {
        Refusal { expected: what }
    }
}

impl From<Refusal> for String {
    fn from(r: Refusal) -> String {
        r.expected
    }
}

/// The header checks every merge of part documents with a study makes (basin, calibration,
/// Monte Carlo): the document's format and version are `expect`; it was written by this
/// [`program`] and its `study_hash` equals `recomputed` (the hash of the study it holds); its
/// study is the first document's (`first` = its file name and study hash; `same_study` the
/// comparison of the two studies).
///
/// # Errors
/// What was expected of the document.
pub fn check_header(
    expect: (&str, u32),
    h: Header<'_>,
    recomputed: &str,
    first: (&str, &str),
    same_study: bool,
) -> Result<(), Refusal> {
    let (format, version) = expect;
    if h.format != format || h.version != version {
        return Err(Refusal::expected(format!(
            "a {format} document of version {version}"
        )));
    }
    if recomputed != h.study_hash || h.program != program() {
        return Err(Refusal::expected(format!(
            "a document written by {} whose study_hash matches its study (found {} from {})",
            program(),
            h.study_hash,
            h.program
        )));
    }
    if h.study_hash != first.1 || !same_study {
        return Err(Refusal::expected(format!(
            "a part of the same study as {} (study hash {}, found {})",
            first.0, first.1, h.study_hash
        )));
    }
    Ok(())
}

/// The parts seen by a merge: each `K` of one `N` at most once.
#[derive(Debug)]
pub struct Parts<'a> {
    /// `shard` or `part`, the word of the messages.
    noun: &'static str,
    /// The first file (the one the others must agree with).
    first: &'a str,
    /// Which file held part `K` (index `K - 1`).
    seen: Vec<Option<&'a str>>,
}

impl<'a> Parts<'a> {
    /// The parts of `n`, the first document being `first`; `noun` names a part in messages.
    pub fn new(noun: &'static str, first: &'a str, n: usize) -> Parts<'a> {
        Parts {
            noun,
            first,
            seen: vec![None; n],
        }
    }

    /// Admit `file`'s part `shard`: of the same `N` as the first (with `how`, a note on how the
    /// study is cut, appended to the message when not empty), `1 <= K <= N`, not seen before.
    ///
    /// # Errors
    /// What was expected of `file`.
    pub fn admit(&mut self, file: &'a str, shard: Shard, how: &str) -> Result<(), Refusal> {
        let (noun, n) = (self.noun, self.seen.len());
        if shard.n != n || shard.k == 0 || shard.k > n {
            return Err(Refusal::expected(format!(
                "a {noun} K/{n}{how} like {} (found {}/{})",
                self.first, shard.k, shard.n
            )));
        }
        if let Some(other) = self.seen[shard.k - 1] {
            return Err(Refusal::expected(format!(
                "{noun} {}/{n} only once (also in {other})",
                shard.k
            )));
        }
        self.seen[shard.k - 1] = Some(file);
        Ok(())
    }

    /// Admit part document `file` of a study (the merges of the basin, calibration and Monte
    /// Carlo studies): its header `h` checked against `expect` and the first document
    /// ([`check_header`]; `study` = the recomputed hash of the study it holds and whether that
    /// study is the first document's, `first_hash` the first document's study hash), then its
    /// part `shard` admitted ([`Parts::admit`]).
    ///
    /// # Errors
    /// What was expected of `file`.
    pub fn admit_document(
        &mut self,
        file: &'a str,
        expect: (&str, u32),
        h: Header<'_>,
        study: (&str, bool),
        first_hash: &str,
        shard: Shard,
    ) -> Result<(), Refusal> {
        check_header(expect, h, study.0, (self.first, first_hash), study.1)?;
        self.admit(file, shard, "")
    }

    /// Every part admitted?
    ///
    /// # Errors
    /// `(summary of the files, "all N parts (missing K/N, ...)")`.
    pub fn complete(&self, files: usize) -> Result<(), (String, String)> {
        match super::missing_parts(&self.seen) {
            None => Ok(()),
            Some(missing) => Err((
                format!("{files} file(s)"),
                format!("all {} {}s (missing {missing})", self.seen.len(), self.noun),
            )),
        }
    }
}

/// "Part `K/N` holds exactly its items, in order": `got` (the indices a document holds) must
/// equal `expect` (the indices of the part); `items` names them (`points`, `cells`, ...).
///
/// # Errors
/// What was expected, with the counts.
pub fn check_items(
    noun: &str,
    items: &str,
    shard: Shard,
    expect: &[usize],
    got: &[usize],
) -> Result<(), Refusal> {
    if got == expect {
        return Ok(());
    }
    Err(Refusal::expected(format!(
        "the {} {items} of {noun} {}/{} in index order (found {})",
        expect.len(),
        shard.k,
        shard.n,
        got.len()
    )))
}

/// The content hash check: `found` (the document's `results_hash`) must equal `recomputed`.
///
/// # Errors
/// What was expected.
pub fn check_hash(items: &str, found: &str, recomputed: &str) -> Result<(), Refusal> {
    if found == recomputed {
        return Ok(());
    }
    Err(Refusal::expected(format!(
        "{items} unchanged since they were computed: results_hash {found} in the document, {recomputed} recomputed from its {items} (a value was edited or the file damaged)"
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_known_values() {
        // The published FNV-1a 64 test vectors (the empty string is the offset basis).
        assert_eq!(fnv1a_hex(""), "cbf29ce484222325");
        assert_eq!(fnv1a_hex("a"), "af63dc4c8601ec8c");
        assert_eq!(fnv1a_hex("foobar"), "85944171f73967e8");
    }

    #[test]
    fn parts_once_each_and_complete() {
        let mut p = Parts::new("part", "a.json", 3);
        p.admit("a.json", Shard { k: 2, n: 3 }, "").unwrap();
        let e = p
            .admit("b.json", Shard { k: 2, n: 3 }, "")
            .unwrap_err()
            .expected;
        assert!(e.contains("part 2/3 only once (also in a.json)"), "{e}");
        let e = p
            .admit("c.json", Shard { k: 1, n: 4 }, " cut by rows")
            .unwrap_err()
            .expected;
        assert!(
            e.contains("a part K/3 cut by rows like a.json (found 1/4)"),
            "{e}"
        );
        p.admit("d.json", Shard { k: 3, n: 3 }, "").unwrap();
        let (f, e) = p.complete(2).unwrap_err();
        assert_eq!(f, "2 file(s)");
        assert!(e.contains("all 3 parts (missing 1/3)"), "{e}");
        p.admit("e.json", Shard { k: 1, n: 3 }, "").unwrap();
        assert!(p.complete(3).is_ok());
    }

    #[test]
    fn items_and_hash() {
        let s = Shard { k: 1, n: 2 };
        assert!(check_items("shard", "points", s, &[0, 2], &[0, 2]).is_ok());
        let e = check_items("shard", "points", s, &[0, 2], &[2, 0])
            .unwrap_err()
            .expected;
        assert!(
            e.contains("the 2 points of shard 1/2 in index order (found 2)"),
            "{e}"
        );
        let h = results_hash(s, &[1.0f64, 2.0]);
        assert_eq!(h, results_hash(s, &[1.0f64, 2.0]));
        assert_ne!(h, results_hash(s, &[1.0f64, 2.0000000000000004]));
        assert_ne!(h, results_hash(Shard { k: 2, n: 2 }, &[1.0f64, 2.0]));
        assert!(check_hash("points", &h, &h).is_ok());
        assert!(check_hash("points", "0", &h)
            .unwrap_err()
            .expected
            .contains("edited"));
    }
}
