//! The work units of a distributed optimisation: the sweeps of disjoint ranges of geometry
//! groups, merged by `optimise::finish`, give the outcome of one `optimise::run`, bit for bit,
//! for every split, in any order, with ties in the ranking order (two photometry candidates
//! with the same file rank equal on every objective and are told apart by the combination
//! index only).

#[path = "optimise/support.rs"]
mod support;

use roadlux::optimise::*;

fn request(top_k: usize) -> Request {
    let p = support::photometry(support::ITALO);
    let twin = |name: &str| Candidate {
        name: name.into(),
        photometry: p.clone(),
        power_w: None,
    };
    Request {
        base: support::standard("M4"),
        vary: Vary {
            height_m: Values::List(vec![8.0, 10.0, 12.0]),
            tilt_deg: Values::List(vec![0.0, 10.0]),
            photometry: vec![twin("a"), twin("b")],
            flux_factor: Values::List(vec![0.7, 0.85, 1.0]),
            ..Vary::default()
        },
        spacing: Spacing::Max(SpacingSearch {
            min_m: 24.0,
            max_m: 44.0,
            step_m: 5.0,
            refine_m: None,
        }),
        ranking: Ranking {
            rank_by: Objective::WPerKm,
            top_k,
            pareto: vec![Objective::Spacing, Objective::WPerKm, Objective::Dp],
        },
        ..Request::default()
    }
}

/// Every field of the outcome, floats by their shortest round-trip text (equal text = equal
/// bits for finite values).
fn print(o: &Outcome) -> String {
    format!("{o:?}")
}

fn split(plan: &Plan, size: u64) -> Vec<Partial> {
    let groups = plan.groups();
    let mut parts = Vec::new();
    let mut lo = 0;
    while lo < groups {
        let hi = (lo + size).min(groups);
        parts.push(run_groups(plan, &Control::none(), lo, hi));
        lo = hi;
    }
    parts
}

#[test]
fn merged_units_equal_one_run_for_every_split_with_ties() {
    for top_k in [3, 40] {
        let req = request(top_k);
        let plan = plan(&req).unwrap();
        assert_eq!(plan.total(), 36);
        assert_eq!(plan.groups(), 12, "3 flux factors per geometry group");
        let one = run(&plan, &Control::none()).unwrap();
        assert!(!one.cancelled);
        assert!(
            one.passing >= 4,
            "enough passing options to rank: {}",
            one.passing
        );
        // the twins tie on every objective: some returned neighbours differ only by index
        let ties = one
            .top
            .windows(2)
            .filter(|w| w[0].verified.objectives == w[1].verified.objectives)
            .count();
        assert!(ties > 0, "no tie in the top-{top_k}");
        assert!(!one.pareto.is_empty());
        let reference = print(&one);
        for size in [1, 2, 5, 7, 12] {
            let parts = split(&plan, size);
            let merged = finish(&plan, parts.clone()).unwrap();
            assert_eq!(
                print(&merged),
                reference,
                "top_k {top_k}, units of {size} groups"
            );
            // the order the units finish in does not matter
            let mut reversed = parts;
            reversed.reverse();
            let merged = finish(&plan, reversed).unwrap();
            assert_eq!(print(&merged), reference, "top_k {top_k}, {size}, reversed");
        }
    }
}

#[test]
fn a_missing_unit_makes_the_merge_partial() {
    let req = request(3);
    let plan = plan(&req).unwrap();
    let mut parts = split(&plan, 4);
    parts.pop();
    let Err(c) = finish(&plan, parts) else {
        panic!("a merge without every unit was complete")
    };
    assert!(c.partial.cancelled);
    assert_eq!(c.partial.done, plan.combinations_in(0, 8));
}
