//! A bounded cache of parsed inline photometry (`{"ldt": "…"}` / `{"ies": "…"}` in a scheme):
//! a client that sends the same file text with every request has it parsed once. Measured in
//! docs/PERFORMANCE.md ("HTTP throughput"): parsing the two-lane example's 5.7 kB EULUMDAT text
//! cost more instructions than its evaluation.
//!
//! Content-addressed: the key is a hash of the exact text and the parse options (tilt file
//! contents, lamp tilt), and an entry keeps the text and options it was parsed from, which a
//! hit compares byte for byte, so a hit is the parse of the same input (a hash collision is a
//! miss). Only successful parses are kept; a rejected text is parsed (and reported) each time.
//! Bounded by entries and by bytes (the text plus the parsed table), least recently used
//! evicted; hits, misses and the held bytes are counted in /metrics.

use std::hash::{BuildHasher, Hasher, RandomState};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::api::store::LruStore;
use crate::photometry::{self, ParseFailure, ParseOptions, Photometry, ValidationReport};

/// Most entries held by default.
pub const DEFAULT_MAX_ENTRIES: usize = 64;
/// Most bytes held by default (texts plus parsed tables).
pub const DEFAULT_MAX_BYTES: usize = 16 * 1024 * 1024;

/// A successful parse of inline photometry text: the model (shared by every scheme that uses
/// the same text) and the reader's warnings.
#[derive(Debug)]
pub struct InlineParse {
    pub photometry: Arc<Photometry>,
    pub report: ValidationReport,
}

struct Entry {
    text: String,
    tilt_data: Option<String>,
    lamp_tilt_bits: Option<u64>,
    parse: Arc<InlineParse>,
}

impl Entry {
    fn is_for(&self, text: &str, opts: &ParseOptions) -> bool {
        self.text == text
            && self.tilt_data == opts.tilt_data
            && self.lamp_tilt_bits == opts.tilt_angle_deg.map(f64::to_bits)
    }
}

/// Counters and gauges of the cache for /metrics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CacheStats {
    pub hits: u64,
    pub misses: u64,
    pub entries: u64,
    pub bytes: u64,
    pub budget_bytes: u64,
}

pub struct InlinePhotometryCache {
    store: LruStore<Entry>,
    hasher: RandomState,
    hits: AtomicU64,
    misses: AtomicU64,
}

impl Default for InlinePhotometryCache {
    fn default() -> Self {
        Self::new(DEFAULT_MAX_ENTRIES, DEFAULT_MAX_BYTES)
    }
}

impl InlinePhotometryCache {
    pub fn new(max_entries: usize, max_bytes: usize) -> Self {
        InlinePhotometryCache {
            store: LruStore::new(max_entries, max_bytes),
            hasher: RandomState::new(),
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
        }
    }

    /// The parse of `text` with `opts`: from the cache when the same text and options were
    /// parsed before, else parsed now (and kept when it succeeds and fits the byte bound).
    pub fn parse(&self, text: &str, opts: &ParseOptions) -> Result<Arc<InlineParse>, ParseFailure> {
        let key = self.key(text, opts);
        if let Some(e) = self.store.get(&key)
            && e.is_for(text, opts)
        {
            self.hits.fetch_add(1, Ordering::Relaxed);
            return Ok(e.parse.clone());
        }
        self.misses.fetch_add(1, Ordering::Relaxed);
        let parsed = photometry::parse(text, opts)?;
        let parse = Arc::new(InlineParse {
            photometry: Arc::new(parsed.photometry),
            report: parsed.report,
        });
        let entry = Entry {
            text: text.to_string(),
            tilt_data: opts.tilt_data.clone(),
            lamp_tilt_bits: opts.tilt_angle_deg.map(f64::to_bits),
            parse: parse.clone(),
        };
        let bytes = held_bytes(&entry);
        if self.store.fits(bytes) {
            // A colliding key keeps its first entry: this input is then parsed every time.
            self.store.insert(key, bytes, || entry);
        }
        Ok(parse)
    }

    pub fn stats(&self) -> CacheStats {
        CacheStats {
            hits: self.hits.load(Ordering::Relaxed),
            misses: self.misses.load(Ordering::Relaxed),
            entries: self.store.len() as u64,
            bytes: self.store.bytes() as u64,
            budget_bytes: self.store.max_bytes() as u64,
        }
    }

    /// Hash of the text and the options (keyed per process, so clients cannot aim at one key),
    /// each part length-prefixed so that no two inputs share their byte stream.
    fn key(&self, text: &str, opts: &ParseOptions) -> String {
        // every option by name: a new option fails to compile here until it is in the key
        // (and in `Entry::is_for`)
        let ParseOptions {
            tilt_data,
            tilt_angle_deg,
        } = opts;
        let mut h = self.hasher.build_hasher();
        h.write_usize(text.len());
        h.write(text.as_bytes());
        match tilt_data {
            Some(t) => {
                h.write_u8(1);
                h.write_usize(t.len());
                h.write(t.as_bytes());
            }
            None => h.write_u8(0),
        }
        match tilt_angle_deg {
            Some(a) => {
                h.write_u8(1);
                h.write_u64(a.to_bits());
            }
            None => h.write_u8(0),
        }
        format!("{:016x}", h.finish())
    }
}

/// Bytes an entry holds: its text and options, the parsed table and the warnings.
fn held_bytes(e: &Entry) -> usize {
    let warnings: usize = e
        .parse
        .report
        .warnings
        .iter()
        .map(|w| 64 + w.field.len() + w.message.len())
        .sum();
    e.text.len()
        + e.tilt_data.as_ref().map_or(0, String::len)
        + e.parse.photometry.heap_bytes()
        + warnings
        + 256
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ldt() -> String {
        let v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/examples/two-lane-m-class.json"
            ))
            .unwrap(),
        )
        .unwrap();
        v["rows"][0]["photometry"]["ldt"]
            .as_str()
            .unwrap()
            .to_string()
    }

    #[test]
    fn a_hit_is_the_same_parse_as_a_fresh_one() {
        let cache = InlinePhotometryCache::default();
        let text = ldt();
        let opts = ParseOptions::default();
        let first = cache.parse(&text, &opts).unwrap();
        let second = cache.parse(&text.clone(), &opts).unwrap();
        assert!(Arc::ptr_eq(&first, &second), "the second call is a hit");
        let fresh = photometry::parse(&text, &opts).unwrap();
        assert_eq!(*second.photometry, fresh.photometry);
        assert_eq!(second.report, fresh.report);
        let s = cache.stats();
        assert_eq!((s.hits, s.misses, s.entries), (1, 1, 1));
        assert!(s.bytes as usize > text.len());
    }

    #[test]
    fn other_text_or_options_are_misses() {
        let cache = InlinePhotometryCache::default();
        let text = ldt();
        let a = cache.parse(&text, &ParseOptions::default()).unwrap();
        // One byte more in the company line: another file.
        let other = text.replacen("(synthetic)", "(synthetic).", 1);
        assert_ne!(other, text);
        let b = cache.parse(&other, &ParseOptions::default()).unwrap();
        assert!(!Arc::ptr_eq(&a, &b));
        let tilted = ParseOptions {
            tilt_data: None,
            tilt_angle_deg: Some(5.0),
        };
        let c = cache.parse(&text, &tilted).unwrap();
        assert!(!Arc::ptr_eq(&a, &c));
        assert_eq!(cache.stats().misses, 3);
        assert_eq!(cache.stats().hits, 0);
    }

    #[test]
    fn a_rejected_text_is_not_kept_and_gives_the_parse_errors() {
        let cache = InlinePhotometryCache::default();
        let bad = "not a photometry file";
        let e1 = cache.parse(bad, &ParseOptions::default()).unwrap_err();
        let e2 = cache.parse(bad, &ParseOptions::default()).unwrap_err();
        assert_eq!(e1, e2);
        assert_eq!(
            e1,
            photometry::parse(bad, &ParseOptions::default()).unwrap_err()
        );
        let s = cache.stats();
        assert_eq!((s.hits, s.misses, s.entries), (0, 2, 0));
    }

    #[test]
    fn bounds_hold_by_entries_and_bytes() {
        let text = ldt();
        let by_count = InlinePhotometryCache::new(2, usize::MAX);
        for i in 0..4 {
            let t = format!("{text}{}", "\n".repeat(i));
            by_count.parse(&t, &ParseOptions::default()).unwrap();
        }
        assert_eq!(by_count.stats().entries, 2);
        // A budget below one entry keeps nothing, and every call still parses.
        let tiny = InlinePhotometryCache::new(8, 1000);
        tiny.parse(&text, &ParseOptions::default()).unwrap();
        tiny.parse(&text, &ParseOptions::default()).unwrap();
        let s = tiny.stats();
        assert_eq!((s.entries, s.bytes, s.misses), (0, 0, 2));
    }
}
