//! The discretizer's cells and boundaries, and the critic table.

use pg_rl::{Axis, Discretizer, StateError, TabularCritic};
use proptest::prelude::*;

/// The model's §8 grid for θˢ = π/6: cell 0 is θ < 0, cells 1..=8 split [0, 2θˢ]
/// (closed on the right at 2θˢ), cell 9 is θ > 2θˢ; θˢ is exactly a boundary and goes up.
#[test]
fn card_theta_grid() {
    let ts = std::f64::consts::FRAC_PI_6;
    let d = Discretizer::shibata_theta(ts).unwrap();
    assert_eq!(d.cells(), 10);
    let cell = |theta: f64| d.cell(&[theta, 1.0]).unwrap();
    let h = 2.0 * ts / 8.0;
    assert_eq!(cell(f64::NEG_INFINITY), 0);
    assert_eq!(cell(-1e-300), 0);
    assert_eq!(cell(-0.0), 1, "−0 equals the boundary 0");
    assert_eq!(cell(0.0), 1);
    assert_eq!(cell(0.5 * h), 1);
    assert_eq!(
        cell(ts),
        5,
        "θˢ sits on the boundary of cells 4 and 5 and goes to 5"
    );
    assert_eq!(cell(ts.next_down()), 4);
    assert_eq!(cell(2.0 * ts), 8, "2θˢ closes cell 8");
    assert_eq!(cell((2.0 * ts).next_up()), 9);
    assert_eq!(cell(f64::INFINITY), 9);
    let axis = &d.axes()[0];
    assert_eq!(axis.boundary(4), Some(ts), "2θˢ·4/8 is exact");
    for k in 1..8 {
        let b = axis.boundary(k).unwrap();
        assert_eq!(cell(b), k + 1, "boundary b_{k} goes to the cell above");
        assert_eq!(cell(b.next_down()), k, "just below b_{k}");
    }
    assert_eq!(
        d.cell(&[f64::NAN]).unwrap_err(),
        StateError::NotANumber { component: 0 }
    );
    assert_eq!(
        d.cell(&Vec::<f64>::new()).unwrap_err(),
        StateError::MissingComponent { component: 0 }
    );
}

#[test]
fn product_grid_is_row_major() {
    let a = Axis::new(1, 0.0, 1.0, 2).unwrap(); // 4 cells, reads component 1
    let b = Axis::new(0, -1.0, 1.0, 3).unwrap(); // 5 cells, reads component 0
    let d = Discretizer::product(vec![a, b]).unwrap();
    assert_eq!(d.cells(), 20);
    // component 1 = 0.75 → cell 2 of a; component 0 = −0.9 → cell 1 of b.
    assert_eq!(d.cell(&[-0.9, 0.75]).unwrap(), 2 * 5 + 1);
    assert_eq!(d.cell(&[5.0, -5.0]).unwrap(), 4);
    assert_eq!(d.cell(&[-5.0, 5.0]).unwrap(), 3 * 5);
}

#[test]
fn bad_grids_are_rejected() {
    assert_eq!(
        Discretizer::uniform(0, 1.0, 1.0, 4).unwrap_err().field(),
        "axes[0].lower"
    );
    assert_eq!(
        Discretizer::uniform(0, 0.0, f64::INFINITY, 4)
            .unwrap_err()
            .field(),
        "axes[0].upper"
    );
    assert_eq!(
        Discretizer::uniform(0, 0.0, 1.0, 0).unwrap_err().field(),
        "axes[0].intervals"
    );
    assert_eq!(Discretizer::product(vec![]).unwrap_err().field(), "axes");
    let big = Axis::new(0, 0.0, 1.0, 5000).unwrap();
    assert_eq!(
        Discretizer::product(vec![big.clone(), big])
            .unwrap_err()
            .field(),
        "axes"
    );
    assert!(Discretizer::shibata_theta(-0.1).is_err());
    // Deserializing checks too.
    let bad = r#"{"axes":[{"component":0,"lower":2.0,"upper":1.0,"intervals":3}]}"#;
    assert!(serde_json::from_str::<Discretizer>(bad).is_err());
}

#[test]
fn critic_table() {
    let mut c = TabularCritic::new(Discretizer::uniform(0, 0.0, 1.0, 2).unwrap(), 0.5).unwrap();
    assert_eq!(c.values(), &[0.5; 4]);
    c.set_value(3, -1.0).unwrap();
    assert_eq!(c.value(&7.0).unwrap(), -1.0);
    assert!(c.set_value(4, 0.0).is_err());
    assert!(c.set_value(0, f64::NAN).is_err());
    assert!(
        TabularCritic::new(Discretizer::uniform(0, 0.0, 1.0, 2).unwrap(), f64::INFINITY).is_err()
    );
}

proptest! {
    /// Cells are monotone in the value, and a value is in cell k exactly when it lies
    /// between the documented boundaries of that cell.
    #[test]
    fn cells_follow_the_documented_boundaries(
        lower in -10.0f64..10.0,
        width in 1e-3f64..100.0,
        n in 1usize..50,
        xs in prop::collection::vec(-200.0f64..200.0, 2),
    ) {
        let axis = Axis::new(0, lower, lower + width, n).unwrap();
        let (x, y) = (xs[0].min(xs[1]), xs[0].max(xs[1]));
        let (cx, cy) = (axis.cell_of(x).unwrap(), axis.cell_of(y).unwrap());
        prop_assert!(cx <= cy);
        let upper = axis.upper();
        let c = cx;
        if x < lower {
            prop_assert_eq!(c, 0);
        } else if x > upper {
            prop_assert_eq!(c, n + 1);
        } else {
            let lo = axis.boundary(c - 1).unwrap();
            let hi = axis.boundary(c).unwrap();
            prop_assert!(x >= lo);
            prop_assert!(x < hi || (c == n && x <= hi));
        }
        // Boundaries themselves.
        let k = (x.abs() as usize) % (n + 1);
        let b = axis.boundary(k).unwrap();
        prop_assert_eq!(axis.cell_of(b).unwrap(), (k + 1).min(n));
    }
}
