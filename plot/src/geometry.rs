//! Plane geometry in data coordinates: clipping polylines to the plot area
//! (with NaN breaks) and polygons to half-planes `c0 + a x + b y > 0`.

/// A point `(x, y)` in data coordinates.
pub type Point = (f64, f64);

/// An axis-aligned rectangle `x0..x1 × y0..y1` in data coordinates
/// (`x0 <= x1`, `y0 <= y1`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Left edge.
    pub x0: f64,
    /// Right edge.
    pub x1: f64,
    /// Bottom edge.
    pub y0: f64,
    /// Top edge.
    pub y1: f64,
}

impl Bounds {
    /// The rectangle spanned by two ranges, whatever the order of their ends.
    pub fn new(x: (f64, f64), y: (f64, f64)) -> Self {
        Self { x0: x.0.min(x.1), x1: x.0.max(x.1), y0: y.0.min(y.1), y1: y.0.max(y.1) }
    }

    /// Whether `p` lies in the closed rectangle.
    pub fn contains(&self, p: Point) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }

    /// The corners, counter-clockwise from `(x0, y0)`.
    pub fn corners(&self) -> Vec<Point> {
        vec![(self.x0, self.y0), (self.x1, self.y0), (self.x1, self.y1), (self.x0, self.y1)]
    }
}

/// The part of the segment `p`–`q` inside `b` (Liang-Barsky), as the
/// parameters `0 <= t0 <= t1 <= 1` of `p + t (q - p)`; `None` if it misses.
pub fn clip_segment(p: Point, q: Point, b: &Bounds) -> Option<(f64, f64)> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (denominator, numerator) in [(-dx, p.0 - b.x0), (dx, b.x1 - p.0), (-dy, p.1 - b.y0), (dy, b.y1 - p.1)] {
        if denominator == 0.0 {
            if numerator < 0.0 {
                return None;
            }
        } else {
            let t = numerator / denominator;
            if denominator < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// The visible pieces of a polyline: its parts inside `b`, split wherever
/// it leaves the rectangle or meets a point with a NaN (or infinite)
/// coordinate. Pieces of fewer than two points are dropped.
pub fn polyline_runs(points: &[Point], b: &Bounds) -> Vec<Vec<Point>> {
    let mut runs: Vec<Vec<Point>> = Vec::new();
    // Whether the last run ends at the end of the last segment, unclipped.
    let mut open = false;
    for w in points.windows(2) {
        let (p, q) = (w[0], w[1]);
        // Also the differences: `1e308 - -1e308` overflows.
        let finite = [p.0, p.1, q.0, q.1, q.0 - p.0, q.1 - p.1].iter().all(|v| v.is_finite());
        let clipped = if finite { clip_segment(p, q, b) } else { None };
        let Some((t0, t1)) = clipped else {
            open = false;
            continue;
        };
        let at = |t: f64| (p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1));
        let (start, end) = (if t0 == 0.0 { p } else { at(t0) }, if t1 == 1.0 { q } else { at(t1) });
        match runs.last_mut() {
            Some(run) if open && t0 == 0.0 => run.push(end),
            _ => runs.push(vec![start, end]),
        }
        open = t1 == 1.0;
    }
    runs
}

/// The open half-plane `c0 + a x + b y > 0` (the form of the paper's
/// inequalities (36) and (64), there with `c0 = 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfPlane {
    /// Constant term.
    pub c0: f64,
    /// Coefficient of x.
    pub a: f64,
    /// Coefficient of y.
    pub b: f64,
}

impl HalfPlane {
    /// `c0 + a x + b y > 0`.
    pub fn new(c0: f64, a: f64, b: f64) -> Self {
        Self { c0, a, b }
    }

    /// `c0 + a x + b y` at `p`: positive inside.
    pub fn value(&self, p: Point) -> f64 {
        self.c0 + self.a * p.0 + self.b * p.1
    }

    /// Whether `p` satisfies the inequality.
    pub fn contains(&self, p: Point) -> bool {
        self.value(p) > 0.0
    }

    /// The piece of the boundary line `c0 + a x + b y = 0` inside `bounds`
    /// (`None` if it misses the rectangle or `a = b = 0`).
    pub fn boundary(&self, bounds: &Bounds) -> Option<(Point, Point)> {
        let (p, q) = if self.b.abs() >= self.a.abs() && self.b != 0.0 {
            let y = |x: f64| -(self.c0 + self.a * x) / self.b;
            ((bounds.x0, y(bounds.x0)), (bounds.x1, y(bounds.x1)))
        } else if self.a != 0.0 {
            let x = |y: f64| -(self.c0 + self.b * y) / self.a;
            ((x(bounds.y0), bounds.y0), (x(bounds.y1), bounds.y1))
        } else {
            return None;
        };
        let (t0, t1) = clip_segment(p, q, bounds)?;
        let at = |t: f64| (p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1));
        Some((at(t0), at(t1)))
    }
}

/// The part of a convex polygon where `h` holds (Sutherland-Hodgman; the
/// boundary itself is kept, so the result is closed).
pub fn clip_polygon(polygon: &[Point], h: &HalfPlane) -> Vec<Point> {
    let mut out = Vec::with_capacity(polygon.len() + 1);
    for (i, &p) in polygon.iter().enumerate() {
        let q = polygon[(i + 1) % polygon.len()];
        let (vp, vq) = (h.value(p), h.value(q));
        if vp >= 0.0 {
            out.push(p);
        }
        if (vp > 0.0 && vq < 0.0) || (vp < 0.0 && vq > 0.0) {
            let t = vp / (vp - vq);
            out.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
        }
    }
    out
}

/// The intersection of half-planes within `bounds`, as a convex polygon
/// (empty, or fewer than three points, if the region misses the rectangle).
pub fn region_polygon(half_planes: &[HalfPlane], bounds: &Bounds) -> Vec<Point> {
    half_planes.iter().fold(bounds.corners(), |polygon, h| clip_polygon(&polygon, h))
}

/// Whether `p` lies inside the polygon (even-odd rule).
pub fn polygon_contains(polygon: &[Point], p: Point) -> bool {
    let mut inside = false;
    for (i, &a) in polygon.iter().enumerate() {
        let b = polygon[(i + 1) % polygon.len()];
        if (a.1 > p.1) != (b.1 > p.1) && p.0 < a.0 + (p.1 - a.1) / (b.1 - a.1) * (b.0 - a.0) {
            inside = !inside;
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;

    const UNIT: Bounds = Bounds { x0: 0.0, x1: 1.0, y0: 0.0, y1: 1.0 };

    #[test]
    fn plot_nan_breaks_the_line() {
        let pts = [(0.1, 0.1), (0.2, 0.2), (f64::NAN, 0.5), (0.4, 0.4), (0.5, 0.5), (0.6, f64::NAN)];
        let runs = polyline_runs(&pts, &UNIT);
        assert_eq!(runs, vec![vec![(0.1, 0.1), (0.2, 0.2)], vec![(0.4, 0.4), (0.5, 0.5)]]);
        // A lone finite point between NaNs draws nothing; so do infinities.
        let lone = [(f64::NAN, 0.0), (0.5, 0.5), (f64::NAN, 0.0), (f64::INFINITY, 0.5), (0.5, 0.5)];
        assert!(polyline_runs(&lone, &UNIT).is_empty());
        let overflow = [(0.5, 1e308), (0.5, -1e308)];
        assert!(polyline_runs(&overflow, &UNIT).is_empty());
    }

    #[test]
    fn plot_clipping_splits_at_the_edges() {
        // In, out through the right edge, back in: two runs meeting x = 1.
        let pts = [(0.5, 0.5), (1.5, 0.5), (1.5, 0.8), (0.5, 0.8), (0.25, 0.8)];
        let runs = polyline_runs(&pts, &UNIT);
        assert_eq!(runs, vec![vec![(0.5, 0.5), (1.0, 0.5)], vec![(1.0, 0.8), (0.5, 0.8), (0.25, 0.8)]]);
        // A segment crossing the whole box is cut at both ends.
        let across = polyline_runs(&[(-1.0, 0.5), (2.0, 0.5)], &UNIT);
        assert_eq!(across, vec![vec![(0.0, 0.5), (1.0, 0.5)]]);
        // Entirely outside: nothing.
        assert!(polyline_runs(&[(2.0, 2.0), (3.0, 2.0)], &UNIT).is_empty());
        assert_eq!(clip_segment((0.0, 2.0), (1.0, 2.0), &UNIT), None);
    }

    #[test]
    fn plot_half_plane_regions() {
        let b = Bounds::new((-1.0, 1.0), (-1.0, 1.0));
        // x + y > 0 is half the square: a triangle.
        let tri = region_polygon(&[HalfPlane::new(0.0, 1.0, 1.0)], &b);
        assert_eq!(tri.len(), 3);
        assert!(polygon_contains(&tri, (0.5, 0.5)) && !polygon_contains(&tri, (-0.5, -0.5)));
        // The paper's (64): 5.26 x + 1.29 y > 0 and -1.42 x - 1.34 y > 0.
        let eq64 = [HalfPlane::new(0.0, 5.26, 1.29), HalfPlane::new(0.0, -1.42, -1.34)];
        let region = region_polygon(&eq64, &Bounds::new((-30.0, 30.0), (-30.0, 30.0)));
        assert!(polygon_contains(&region, (13.4, -22.5)), "the paper's K_dp is inside");
        assert!(!polygon_contains(&region, (-13.4, 22.5)));
        // Contradictory half-planes: empty.
        let empty = region_polygon(&[HalfPlane::new(0.0, 1.0, 0.0), HalfPlane::new(-2.0, 0.0, 0.0)], &b);
        assert!(empty.len() < 3);
        // Boundaries: x = 0.5 (a vertical line), and a line missing the box.
        let vertical = HalfPlane::new(-0.5, 1.0, 0.0).boundary(&b);
        assert_eq!(vertical, Some(((0.5, -1.0), (0.5, 1.0))));
        assert_eq!(HalfPlane::new(-5.0, 1.0, 1.0).boundary(&b), None);
    }
}
