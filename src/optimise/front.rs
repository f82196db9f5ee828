//! Pareto domination and ranking of options.

use std::cmp::Ordering;

use super::{Objective, ObjectiveValues};

/// `a` dominates `b` on `objectives`: no worse on every one and strictly better on at least
/// one (costs per [`Objective::cost`]: spacing maximised, the others minimised).
pub fn dominates(a: &ObjectiveValues, b: &ObjectiveValues, objectives: &[Objective]) -> bool {
    let mut strictly = false;
    for o in objectives {
        let (ca, cb) = (o.cost(a), o.cost(b));
        if ca > cb {
            return false;
        }
        if ca < cb {
            strictly = true;
        }
    }
    strictly
}

/// Indices of the non-dominated items of `values` on `objectives`, in input order.
/// Items with equal objective values are all kept (neither dominates the other).
pub fn pareto_front(values: &[ObjectiveValues], objectives: &[Objective]) -> Vec<usize> {
    (0..values.len())
        .filter(|&i| {
            !values
                .iter()
                .enumerate()
                .any(|(j, v)| j != i && dominates(v, &values[i], objectives))
        })
        .collect()
}

/// Order by `rank_by`, then by the other objectives in [`Objective::ALL`] order, then by
/// `index` (deterministic whatever the evaluation order).
pub fn rank_cmp(
    a: (&ObjectiveValues, u64),
    b: (&ObjectiveValues, u64),
    rank_by: Objective,
) -> Ordering {
    let key = |o: Objective, v: &ObjectiveValues| o.cost(v);
    key(rank_by, a.0)
        .total_cmp(&key(rank_by, b.0))
        .then_with(|| {
            for o in Objective::ALL {
                if o == rank_by {
                    continue;
                }
                let c = key(o, a.0).total_cmp(&key(o, b.0));
                if c != Ordering::Equal {
                    return c;
                }
            }
            Ordering::Equal
        })
        .then(a.1.cmp(&b.1))
}

/// A running Pareto front of (index, values) kept while combinations stream in.
#[derive(Debug, Default, Clone)]
pub(crate) struct Front<T> {
    pub items: Vec<(ObjectiveValues, u64, T)>,
}

impl<T> Front<T> {
    /// Insert unless dominated; drop the members the newcomer dominates.
    pub fn insert(&mut self, v: ObjectiveValues, index: u64, t: T, objectives: &[Objective]) {
        if self
            .items
            .iter()
            .any(|(w, _, _)| dominates(w, &v, objectives))
        {
            return;
        }
        self.items.retain(|(w, _, _)| !dominates(&v, w, objectives));
        self.items.push((v, index, t));
    }
}

/// A running top-K (kept sorted) with `reserve` extra slots so that options dropped by the
/// re-verification can be replaced.
#[derive(Debug, Clone)]
pub(crate) struct TopK<T> {
    pub cap: usize,
    pub rank_by: Objective,
    pub items: Vec<(ObjectiveValues, u64, T)>,
}

impl<T> TopK<T> {
    pub fn new(cap: usize, rank_by: Objective) -> Self {
        Self {
            cap,
            rank_by,
            items: Vec::new(),
        }
    }
    pub fn insert(&mut self, v: ObjectiveValues, index: u64, t: T) {
        let rb = self.rank_by;
        let pos = self
            .items
            .partition_point(|(w, i, _)| rank_cmp((w, *i), (&v, index), rb) == Ordering::Less);
        if pos >= self.cap {
            return;
        }
        self.items.insert(pos, (v, index, t));
        self.items.truncate(self.cap);
    }
}
