//! [`AstMap`]: a map keyed by Z3 terms, released in a fixed order.

use std::collections::HashMap;

/// A map keyed by Z3 terms that holds them in a `Vec`, so they are released in a fixed
/// order: Z3 reuses the ids of released terms, and its search follows term ids, so a
/// `HashMap<Bool, _>` (released in a random order per process) made the margin steps
/// after it differ from run to run. The index is a `HashMap` of plain numbers (Z3's hash
/// of the term through a fixed-key hasher).
pub struct AstMap<K, V> {
    entries: Vec<(K, V)>,
    index: HashMap<u64, Vec<usize>>,
}

impl<K, V> Default for AstMap<K, V> {
    fn default() -> Self {
        AstMap {
            entries: Vec::new(),
            index: HashMap::new(),
        }
    }
}

impl<K: z3::ast::Ast + std::hash::Hash + PartialEq, V> AstMap<K, V> {
    fn key(k: &K) -> u64 {
        use std::hash::Hasher;
        // `DefaultHasher::new()`: the same keys in every process
        let mut h = std::collections::hash_map::DefaultHasher::new();
        k.hash(&mut h);
        h.finish()
    }
    /// The value of `k`.
    pub fn get(&self, k: &K) -> Option<&V> {
        self.index
            .get(&Self::key(k))?
            .iter()
            .map(|&i| &self.entries[i])
            .find(|(e, _)| e == k)
            .map(|(_, v)| v)
    }
    /// Sets the value of `k` (keeps the first one).
    pub fn insert(&mut self, k: K, v: V) {
        if self.get(&k).is_some() {
            return;
        }
        let i = self.entries.len();
        self.index.entry(Self::key(&k)).or_default().push(i);
        self.entries.push((k, v));
    }
}
