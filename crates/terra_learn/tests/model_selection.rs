//! Cross-validation and grid search on the iris fixture.
#![allow(clippy::unwrap_used)]

mod common;

use terra_learn::svm::{Kernel, SvmParams, cross_validate, grid_search};

#[test]
fn cross_validation_is_seeded_and_sane() {
    let case = common::load_case(
        "iris_rbf_prob",
        SvmParams::c_svc(Kernel::Rbf { gamma: 0.5 }),
    );
    let params = SvmParams::c_svc(Kernel::Rbf { gamma: 0.5 }).c(10.0);
    let a = cross_validate(&params, &case.data, 5, 1).unwrap();
    let b = cross_validate(&params, &case.data, 5, 1).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.predicted.len(), 150);
    // Iris with a reasonable RBF SVM is well above chance (1/3) in CV.
    assert!(a.accuracy > 0.85, "{}", a.accuracy);
    assert!(cross_validate(&params, &case.data, 1, 1).is_err());
}

#[test]
fn grid_search_covers_the_grid_and_picks_the_best() {
    let case = common::load_case(
        "iris_rbf_prob",
        SvmParams::c_svc(Kernel::Rbf { gamma: 0.5 }),
    );
    let params = SvmParams::c_svc(Kernel::Rbf { gamma: 1.0 });
    let cs = [0.01, 1.0, 100.0];
    let gammas = [0.01, 0.5];
    let g = grid_search(&params, &case.data, &cs, &gammas, 5, 3).unwrap();
    assert_eq!(g.cells.len(), 6);
    for cell in &g.cells {
        assert!((0.0..=1.0).contains(&cell.accuracy));
        assert!(cell.accuracy <= g.best.accuracy);
        let single = cross_validate(
            &params
                .clone()
                .c(cell.c)
                .kernel(Kernel::Rbf { gamma: cell.gamma }),
            &case.data,
            5,
            3,
        )
        .unwrap();
        assert_eq!(single.accuracy, cell.accuracy);
    }
    // The best cell is the first one reaching the top accuracy.
    let first_best = g
        .cells
        .iter()
        .find(|c| c.accuracy == g.best.accuracy)
        .unwrap();
    assert_eq!(*first_best, g.best);
    assert!(grid_search(&params, &case.data, &[], &gammas, 5, 3).is_err());
}
