//! A content-addressed store bounded by entry count and by bytes, least recently used evicted.
//! Used for uploaded photometry and r-tables. Ids are the SHA-256 of the uploaded bytes, so
//! uploading the same file twice gives the same id and stores it once.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use sha2::{Digest, Sha256};

/// Lower-case hex SHA-256 of `bytes`.
pub fn content_id(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    let mut s = String::with_capacity(64);
    for b in d {
        s.push_str(&format!("{b:02x}"));
    }
    s
}

struct Slot<V> {
    value: Arc<V>,
    bytes: usize,
    last_used: u64,
}

struct Inner<V> {
    map: HashMap<String, Slot<V>>,
    bytes: usize,
    tick: u64,
}

pub struct LruStore<V> {
    inner: Mutex<Inner<V>>,
    max_entries: usize,
    max_bytes: usize,
}

/// Result of an insert.
pub struct Inserted<V> {
    pub value: Arc<V>,
    /// False when the same content was already stored (idempotent re-upload).
    pub created: bool,
}

impl<V> LruStore<V> {
    pub fn new(max_entries: usize, max_bytes: usize) -> Self {
        LruStore {
            inner: Mutex::new(Inner {
                map: HashMap::new(),
                bytes: 0,
                tick: 0,
            }),
            max_entries: max_entries.max(1),
            max_bytes,
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner<V>> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    pub fn max_bytes(&self) -> usize {
        self.max_bytes
    }

    /// (most entries, most bytes).
    pub fn bounds(&self) -> (usize, usize) {
        (self.max_entries, self.max_bytes)
    }

    /// Looks `id` up and marks it as recently used.
    pub fn get(&self, id: &str) -> Option<Arc<V>> {
        let mut g = self.lock();
        g.tick += 1;
        let t = g.tick;
        g.map.get_mut(id).map(|s| {
            s.last_used = t;
            s.value.clone()
        })
    }

    /// Stores `value` under `id` (if not present), then evicts least recently used entries
    /// until both bounds hold. An entry larger than the byte bound is refused by the caller
    /// before it gets here (see `fits`).
    pub fn insert(&self, id: String, bytes: usize, make: impl FnOnce() -> V) -> Inserted<V> {
        let mut g = self.lock();
        g.tick += 1;
        let t = g.tick;
        if let Some(s) = g.map.get_mut(&id) {
            s.last_used = t;
            return Inserted {
                value: s.value.clone(),
                created: false,
            };
        }
        let value = Arc::new(make());
        g.map.insert(
            id.clone(),
            Slot {
                value: value.clone(),
                bytes,
                last_used: t,
            },
        );
        g.bytes += bytes;
        while g.map.len() > self.max_entries || g.bytes > self.max_bytes {
            let Some(victim) = g
                .map
                .iter()
                .filter(|(k, _)| **k != id)
                .min_by_key(|(_, s)| s.last_used)
                .map(|(k, _)| k.clone())
            else {
                break;
            };
            if let Some(s) = g.map.remove(&victim) {
                g.bytes -= s.bytes;
            }
        }
        Inserted {
            value,
            created: true,
        }
    }

    pub fn fits(&self, bytes: usize) -> bool {
        bytes <= self.max_bytes
    }

    pub fn len(&self) -> usize {
        self.lock().map.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn bytes(&self) -> usize {
        self.lock().bytes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_abc_matches_fips_180_2_example() {
        // FIPS 180-2, Appendix B.1.
        assert_eq!(
            content_id(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn reinsert_is_idempotent() {
        let s = LruStore::new(4, 1000);
        assert!(s.insert("a".into(), 10, || 1).created);
        let again = s.insert("a".into(), 10, || 2);
        assert!(!again.created);
        assert_eq!(*again.value, 1);
        assert_eq!(s.bytes(), 10);
    }

    #[test]
    fn count_bound_evicts_least_recently_used() {
        let s = LruStore::new(2, 1000);
        s.insert("a".into(), 1, || 1);
        s.insert("b".into(), 1, || 2);
        s.get("a"); // b is now the least recently used
        s.insert("c".into(), 1, || 3);
        assert!(s.get("a").is_some());
        assert!(s.get("b").is_none());
        assert!(s.get("c").is_some());
    }

    #[test]
    fn byte_bound_evicts_until_it_holds() {
        let s = LruStore::new(10, 100);
        s.insert("a".into(), 40, || 1);
        s.insert("b".into(), 40, || 2);
        s.insert("c".into(), 40, || 3);
        assert_eq!(s.len(), 2);
        assert!(s.get("a").is_none());
        assert_eq!(s.bytes(), 80);
    }
}
