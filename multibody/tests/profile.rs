//! Speed profiles: exact angle integration, monotonicity and smoothness.
use multibody::*;

#[test]
fn linear_profile_angle_is_exact() {
    let p = SpeedProfile::from_rpm(
        &[(0.0, 0.0), (10.0, 600.0), (20.0, 600.0)],
        Interpolation::Linear,
    )
    .unwrap();
    let w = 600.0 * RPM;
    assert!((p.angle(10.0) - 0.5 * 10.0 * w).abs() < 1e-12);
    assert!((p.angle(15.0) - (5.0 * w + 5.0 * w)).abs() < 1e-10);
    assert!((p.angle(25.0) - (5.0 * w + 15.0 * w)).abs() < 1e-10);
    assert!((p.angle(4.0) - 0.5 * 4.0 * 4.0 * w / 10.0).abs() < 1e-12);
    let (_, s, a) = p.evaluate(3.0);
    assert!((s - 0.3 * w).abs() < 1e-12 && (a - w / 10.0).abs() < 1e-12);
}

/// Composite Simpson over [a, b].
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

#[test]
fn cubic_profile_is_monotone_smooth_and_integrated_exactly() {
    let table = [
        (0.0, 0.0),
        (5.0, 60.0),
        (8.0, 400.0),
        (12.0, 400.0),
        (20.0, 1200.0),
    ];
    let p = SpeedProfile::from_rpm(&table, Interpolation::MonotoneCubic).unwrap();
    let mut prev = -1.0;
    for i in 0..=4000 {
        let t = i as f64 * 0.005;
        let w = p.speed(t);
        assert!(w >= prev - 1e-12, "not monotone at {t}");
        prev = w;
        // speed stays within its segment's values
        assert!(w <= 1200.0 * RPM + 1e-9);
    }
    // flat segment stays flat
    assert!((p.speed(10.0) - 400.0 * RPM).abs() < 1e-12);
    // acceleration is the derivative of the speed, continuous across knots
    for t in [2.0, 5.0, 7.9, 8.0, 13.0, 19.0] {
        let d = (p.speed(t + 1e-6) - p.speed(t - 1e-6)) / 2e-6;
        assert!(
            (p.evaluate(t).2 - d).abs() < 1e-5 * (1.0 + d.abs()),
            "t = {t}"
        );
    }
    // the angle is the integral of the speed (Simpson is exact for the cubic pieces)
    for t in [3.0, 5.0, 9.5, 20.0, 23.0] {
        let mut exact = 0.0;
        let mut a = 0.0;
        for &(tk, _) in &table[1..] {
            let b = tk.min(t);
            if b > a {
                exact += simpson(|s| p.speed(s), a, b, 2);
            }
            a = tk;
        }
        if t > 20.0 {
            exact += (t - 20.0) * 1200.0 * RPM;
        }
        assert!(
            (p.angle(t) - exact).abs() < 1e-9 * exact.max(1.0),
            "t = {t}: {} vs {exact}",
            p.angle(t)
        );
    }
}

#[test]
fn bad_tables_are_rejected() {
    assert!(SpeedProfile::from_rpm(&[], Interpolation::Linear).is_err());
    assert!(SpeedProfile::from_rpm(&[(1.0, 0.0), (1.0, 5.0)], Interpolation::Linear).is_err());
    assert!(SpeedProfile::from_rpm(&[(0.0, f64::NAN)], Interpolation::Linear).is_err());
}
