use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn noise_image(w: usize, h: usize, seed: u64) -> Vec<u8> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..w * h).map(|_| rng.random_range(60..200)).collect()
}

#[test]
fn rectangle_sums_and_spreads_match_brute_force() {
    let (w, h) = (37, 23);
    let grey = noise_image(w, h, 3);
    let ii = IntegralImage::new(w, h, &grey);
    for (u, v, rw, rh) in [(0, 0, w, h), (5, 7, 9, 4), (36, 22, 1, 1), (10, 0, 3, 23)] {
        let pixels: Vec<f64> = (v..v + rh)
            .flat_map(|y| (u..u + rw).map(move |x| (x, y)))
            .map(|(x, y)| f64::from(grey[y * w + x]))
            .collect();
        let sum: f64 = pixels.iter().sum();
        assert_eq!(ii.rect_sum(u, v, rw, rh) as f64, sum);
        let mean = sum / pixels.len() as f64;
        let var = pixels.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / pixels.len() as f64;
        let sd = ii.std_dev(u, v, rw, rh).unwrap_or(0.0);
        assert!(
            (f64::from(sd) - var.sqrt().max(1.0)).abs() < 1e-3,
            "{sd} vs {}",
            var.sqrt()
        );
    }
    assert_eq!(ii.std_dev(30, 20, 10, 10), None);
}

#[test]
fn a_feature_reads_the_same_under_brightness_and_contrast_changes() {
    let (w, h) = (24, 12);
    let grey = noise_image(w, h, 5);
    let brighter: Vec<u8> = grey.iter().map(|&g| g / 2 + 40).collect();
    let [a, b] = [&grey, &brighter].map(|g| IntegralImage::new(w, h, g));
    for f in all_features(24, 12, 2, 3).into_iter().step_by(17) {
        let fa = f.value(&a, 0, 0, 1.0, a.std_dev(0, 0, w, h).unwrap_or(1.0));
        let fb = f.value(&b, 0, 0, 1.0, b.std_dev(0, 0, w, h).unwrap_or(1.0));
        // Halving loses the low bit: within a few per cent of the spread.
        assert!(
            (fa - fb).abs() < 0.05 + 0.05 * fa.abs(),
            "{f:?}: {fa} vs {fb}"
        );
    }
}

/// A dark bar 20 × 4 px (a lever) on a lighter noisy patch 24 × 12, jittered.
fn bar_patch(rng: &mut ChaCha8Rng) -> Vec<u8> {
    let (w, h) = (24usize, 12usize);
    let (dx, dy) = (rng.random_range(0..3usize), rng.random_range(3..6usize));
    let (dark, light) = (rng.random_range(20..70u8), rng.random_range(140..220u8));
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let on = (dx + 1..dx + 21).contains(&x) && (dy..dy + 4).contains(&y);
            let base = if on { dark } else { light };
            base.saturating_add(rng.random_range(0..12))
        })
        .collect()
}

/// A scene of noise, vertical bars and blobs; with a bar of `scale` at `at` if given.
fn scene(seed: u64, bar: Option<([usize; 2], usize)>) -> NegativeImage {
    let (w, h) = (160usize, 120usize);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut grey: Vec<u8> = (0..w * h).map(|_| rng.random_range(120..200)).collect();
    let mut paint = |x0: usize, y0: usize, x1: usize, y1: usize, g: u8| {
        for y in y0..y1.min(h) {
            for x in x0..x1.min(w) {
                grey[y * w + x] = g;
            }
        }
    };
    for _ in 0..6 {
        let (x, y) = (rng.random_range(0..150), rng.random_range(0..100));
        paint(x, y, x + 4, y + 20, rng.random_range(10..80));
        let (x, y) = (rng.random_range(0..140), rng.random_range(0..100));
        paint(x, y, x + 12, y + 12, rng.random_range(10..80));
    }
    let mut exclude = Vec::new();
    if let Some(([x, y], s)) = bar {
        paint(x + s, y + 4 * s, x + 21 * s, y + 8 * s, 40);
        exclude.push(PixelBox {
            u: x as f64,
            v: y as f64,
            width: 24.0 * s as f64,
            height: 12.0 * s as f64,
        });
    }
    NegativeImage {
        width: w,
        height: h,
        grey,
        exclude,
    }
}

fn bar_cascade() -> (Cascade, TrainReport) {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let positives: Vec<Vec<u8>> = (0..300).map(|_| bar_patch(&mut rng)).collect();
    let negatives: Vec<NegativeImage> = (0..20).map(|s| scene(100 + s, None)).collect();
    let params = TrainParams {
        max_stages: 6,
        features: 600,
        negatives: 600,
        ..TrainParams::default()
    };
    match train("bar", [24, 12], &positives, &negatives, &params, |_| {}) {
        Ok(trained) => trained,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn a_trained_cascade_finds_a_bar_at_twice_its_size_and_nothing_in_clutter() {
    let (cascade, report) = bar_cascade();
    assert!(!cascade.stages.is_empty(), "{report:?}");
    assert!(
        report.stages.iter().all(|s| s.hit_rate >= 0.995),
        "{report:?}"
    );
    let with_bar = scene(7, Some(([50, 40], 2)));
    let ii = IntegralImage::new(with_bar.width, with_bar.height, &with_bar.grey);
    let found = detect(&cascade, &ii, None, &DetectParams::default());
    let best = found.first().map(|d| d.bbox.centre());
    assert!(
        best.is_some_and(|[u, v]| (u - 74.0).abs() < 5.0 && (v - 52.0).abs() < 4.0),
        "{found:?}"
    );
    let clutter = scene(8, None);
    let ii = IntegralImage::new(clutter.width, clutter.height, &clutter.grey);
    let none = detect(&cascade, &ii, None, &DetectParams::default());
    assert!(none.is_empty(), "{none:?}");
}

#[test]
fn training_is_a_pure_function_of_its_inputs_and_seed() {
    assert_eq!(bar_cascade().0, bar_cascade().0);
}

#[test]
fn training_refuses_patches_of_the_wrong_size_naming_the_patch() {
    let negatives = vec![scene(1, None)];
    let err = train(
        "x",
        [24, 12],
        &[vec![0; 288], vec![0; 10]],
        &negatives,
        &TrainParams::default(),
        |_| {},
    )
    .err()
    .map(|e| e.to_string())
    .unwrap_or_default();
    assert!(err.contains("positive 1 has 10 pixels"), "{err}");
}

#[test]
fn grouping_keeps_clusters_with_enough_neighbours_as_their_mean_box() {
    let b = |u: f64, v: f64| PixelBox {
        u,
        v,
        width: 20.0,
        height: 10.0,
    };
    let hits = [
        (b(10.0, 10.0), 0.5),
        (b(12.0, 10.0), 1.0),
        (b(11.0, 11.0), 0.2),
        (b(80.0, 5.0), 3.0),
    ];
    let groups = group(&hits, &DetectParams::default());
    assert_eq!(groups.len(), 1);
    assert_eq!(groups[0].neighbours, 3);
    assert!((groups[0].bbox.u - 11.0).abs() < 1e-9 && (groups[0].bbox.v - 31.0 / 3.0).abs() < 1e-9);
    assert_eq!(groups[0].margin, 1.0);
}
