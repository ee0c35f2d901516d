//! The locally essential tree: what one half exports for the other's
//! boxes gives the other half what the whole tree gives.

use super::*;

/// Splits a Plummer set in two halves by x (two "ranks") and checks that
/// the targets of one half, walking the essential tree the other half
/// exports for their boxes, get bit for bit what walking the other half's
/// whole tree gives them. With `mask`, about one in ten of the targets'
/// half is active (individual time steps): the boxes, the groups and the
/// checked targets are the active ones only, and the export shrinks.
fn essential_tree_matches_the_whole_tree(opening: Opening, with_old: bool, mask: bool) {
    let (pos, _) = crate::problems::plummer(6000, 21);
    let mut rng = Rng::new(4);
    let eps: Vec<f64> = (0..pos.len())
        .map(|_| 0.02 + 0.03 * rng.uniform())
        .collect();
    let mass = vec![1.0 / pos.len() as f64; pos.len()];
    let (a, b): (Vec<usize>, Vec<usize>) = (0..pos.len()).partition(|&i| pos[i][0] < 0.1);
    let pick = |idx: &[usize], v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let pos_a: Vec<Vec3> = a.iter().map(|&i| pos[i]).collect();
    let pos_b: Vec<Vec3> = b.iter().map(|&i| pos[i]).collect();
    let (eps_b, mass_a, eps_a) = (pick(&b, &eps), pick(&a, &mass), pick(&a, &eps));
    let tree_a = Octree::build(&pos_a, &mass_a, &eps_a);
    let old: Vec<f64> = pos_b
        .iter()
        .map(|x| 1.0 / (0.1 + norm(*x)).powi(2))
        .collect();
    let a_old = with_old.then_some(&old[..]);
    let flags = random_mask(pos_b.len(), 0.1, 9);
    let active = mask.then_some(&flags[..]);
    let tree_b = Octree::build(&pos_b, &pick(&b, &mass), &eps_b);
    let boxes = essential::target_boxes(&tree_b, a_old, active);
    // A box holds at least a walk group's worth of targets (or a leaf).
    let targets = active.map_or(pos_b.len(), |f| f.iter().filter(|&&x| x).count());
    assert!(boxes.len() > targets / 64, "{} boxes", boxes.len());
    let words = essential::export(&tree_a, &boxes, opening, 1.0);
    let imported = essential::import(&words);
    assert!(
        imported.len() < tree_a.len(),
        "the export is not the whole tree"
    );
    if mask {
        let all = essential::target_boxes(&tree_b, a_old, None);
        let full = essential::import(&essential::export(&tree_a, &all, opening, 1.0));
        assert!(
            imported.len() < full.len(),
            "{} vs {}",
            imported.len(),
            full.len()
        );
        println!(
            "{opening:?} with 10% active: exported {} particles, all active {}",
            imported.len(),
            full.len()
        );
    }
    // The per-target walk at the active targets.
    let on: Vec<usize> = (0..pos_b.len()).filter(|&i| flags[i] || !mask).collect();
    let (pos_on, eps_on) = (
        on.iter().map(|&i| pos_b[i]).collect::<Vec<Vec3>>(),
        pick(&on, &eps_b),
    );
    let old_on = a_old.map(|o| pick(&on, o));
    let (t_old, t_eps) = (old_on.as_deref(), &eps_on[..]);
    let whole = field::<WendlandC4>(&[&tree_a], &pos_on, t_eps, None, opening, t_old, 1.0);
    let essential = field::<WendlandC4>(&[&imported], &pos_on, t_eps, None, opening, t_old, 1.0);
    assert_eq!(whole.acc, essential.acc);
    assert_eq!(whole.potential, essential.potential);
    // The group walk too: every group lies inside one target box. (The
    // group walk leaves out a tree particle whose index is the target's,
    // so the other half's tree is marked foreign, as an import is.)
    let foreign = tree_a.as_foreign();
    let whole = field_grouped::<WendlandC4>(&tree_b, &[&foreign], opening, a_old, 1.0, active);
    let essential = field_grouped::<WendlandC4>(&tree_b, &[&imported], opening, a_old, 1.0, active);
    assert_eq!(whole.acc, essential.acc);
    assert_eq!(whole.potential, essential.potential);
    assert_eq!(whole.interactions, essential.interactions);
    for i in (0..pos_b.len()).filter(|&i| !flags[i] && mask) {
        assert_eq!(whole.acc[i], [0.0; 3]);
        assert_eq!(whole.interactions[i], 0);
    }
    println!(
        "{opening:?}: exported {} of {} particles and {} words",
        imported.len(),
        tree_a.len(),
        words.len()
    );
}

#[test]
fn essential_tree_geometric() {
    essential_tree_matches_the_whole_tree(Opening::Geometric { theta: 0.5 }, false, false);
}

#[test]
fn essential_tree_relative_and_first_step() {
    essential_tree_matches_the_whole_tree(Opening::Relative { tolerance: 0.0025 }, true, false);
    essential_tree_matches_the_whole_tree(Opening::Relative { tolerance: 0.0025 }, false, false);
}

#[test]
fn essential_tree_with_active_subset() {
    essential_tree_matches_the_whole_tree(Opening::Geometric { theta: 0.5 }, false, true);
    essential_tree_matches_the_whole_tree(Opening::Relative { tolerance: 0.0025 }, true, true);
    essential_tree_matches_the_whole_tree(Opening::Relative { tolerance: 0.0025 }, false, true);
}

#[test]
fn an_outlier_does_not_pull_in_the_whole_tree() {
    // Two "ranks" split at x = 0; the second one's particle farthest from
    // the cloud is moved to 10⁴ a. Its box is tiny and far, so the export
    // to that rank barely grows (a single bounding box would take in the
    // whole cloud and export everything).
    let (pos, _) = crate::problems::plummer(8000, 8);
    let (a, b): (Vec<Vec3>, Vec<Vec3>) = pos.iter().partition(|x| x[0] < 0.0);
    let tree_a = Octree::build(&a, &vec![1e-4; a.len()], &vec![0.03; a.len()]);
    let exported = |b: &[Vec3]| {
        let tree_b = Octree::build(b, &vec![1e-4; b.len()], &vec![0.03; b.len()]);
        let boxes = essential::target_boxes(&tree_b, None, None);
        let opening = Opening::Geometric { theta: 0.5 };
        essential::import(&essential::export(&tree_a, &boxes, opening, 1.0)).len()
    };
    let before = exported(&b);
    let mut far = b.clone();
    let k = (0..far.len())
        .max_by(|&i, &j| norm(far[i]).total_cmp(&norm(far[j])))
        .unwrap();
    far[k] = [1e4, 0.0, 0.0];
    let after = exported(&far);
    println!("exported {before} -> {after} of {} particles", a.len());
    assert!(before < a.len() / 2, "{before} of {}", a.len());
    assert!(after as f64 <= 1.1 * before as f64, "{before} -> {after}");
}
