//! The SOM's training loop allocates nothing: a fit's allocations do not grow with its steps,
//! in either order.
use tactus_learn::rows::RowMatrix;
use tactus_learn::som::{Order, Schedule, Som, SomParams};

#[path = "support/counting.rs"]
mod counting;

#[test]
fn training_steps_do_not_allocate() {
    let rows: Vec<Vec<f64>> = (0..50)
        .map(|i| {
            let t = i as f64 * 0.37;
            vec![t.sin(), (0.7 * t).cos(), (1.3 * t).sin(), 0.1 * t]
        })
        .collect();
    let data = RowMatrix::from_rows(&rows).unwrap();
    for order in [Order::Sequential, Order::Shuffled] {
        let measure = |schedule| {
            let som = Som::new(SomParams {
                rows: 3,
                cols: 5,
                schedule,
                order,
                ..SomParams::default()
            })
            .unwrap();
            let before = counting::thread_allocations();
            let fit = som.fit(&data).unwrap();
            let used = counting::thread_allocations() - before;
            drop(fit);
            used
        };
        let few = measure(Schedule::Iterations(10));
        let many = measure(Schedule::Iterations(5000));
        let passes = measure(Schedule::Epochs(40));
        assert_eq!(few, many, "{order:?}: allocations grow with steps");
        assert_eq!(few, passes, "{order:?}: allocations grow with passes");
    }
}
