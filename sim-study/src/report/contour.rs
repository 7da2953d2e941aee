//! Level curves of a sampled scalar field by marching squares (for phase portraits of H).

/// Segments (pairs of points, flattened) of the level `level` of `f` sampled on the grid
/// `xs x ys` (`values[j][i] = f(xs[i], ys[j])`). Cells touching a non-finite sample are skipped,
/// which keeps the singular points of H out of the drawing.
pub fn level_segments(xs: &[f64], ys: &[f64], values: &[Vec<f64>], level: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for j in 0..ys.len().saturating_sub(1) {
        for i in 0..xs.len().saturating_sub(1) {
            // Corners counter-clockwise from bottom-left.
            let corners = [
                (xs[i], ys[j], values[j][i]),
                (xs[i + 1], ys[j], values[j][i + 1]),
                (xs[i + 1], ys[j + 1], values[j + 1][i + 1]),
                (xs[i], ys[j + 1], values[j + 1][i]),
            ];
            if corners.iter().any(|c| !c.2.is_finite()) {
                continue;
            }
            let mut crossings = Vec::with_capacity(4);
            for e in 0..4 {
                let (xa, ya, va) = corners[e];
                let (xb, yb, vb) = corners[(e + 1) % 4];
                if (va < level) != (vb < level) {
                    let t = (level - va) / (vb - va);
                    crossings.push((xa + t * (xb - xa), ya + t * (yb - ya)));
                }
            }
            // 2 crossings: one segment; 4 (saddle cell): pair them in edge order.
            for pair in crossings.chunks_exact(2) {
                out.push(pair[0]);
                out.push(pair[1]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_level_lies_on_the_circle() {
        let xs: Vec<f64> = (0..41).map(|i| -2.0 + 0.1 * i as f64).collect();
        let ys = xs.clone();
        let values: Vec<Vec<f64>> = ys
            .iter()
            .map(|y| xs.iter().map(|x| x * x + y * y).collect())
            .collect();
        let segs = level_segments(&xs, &ys, &values, 1.0);
        assert!(segs.len() > 40);
        for p in &segs {
            let r = (p.0 * p.0 + p.1 * p.1).sqrt();
            assert!((r - 1.0).abs() < 0.01, "point {p:?} at radius {r}");
        }
    }
}
