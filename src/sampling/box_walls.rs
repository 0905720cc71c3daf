//! The inner walls of a box tank as a regular grid of boundary particles, one layer
//! at the wall surface, spacing at most the fluid spacing (a stand-in until the
//! Poisson-disk sampler of issue 3 replaces it).

/// Points on the floor, the four side walls and, if `closed_top`, the ceiling of the
/// box `min..max`, on a grid whose spacing along each edge is the largest that divides
/// it into steps no longer than `spacing`. Edge and corner points appear once.
pub fn sample_box_walls(min: [f64; 3], max: [f64; 3], spacing: f64, closed_top: bool) -> Vec<[f64; 3]> {
    let n: Vec<usize> = (0..3).map(|a| (((max[a] - min[a]) / spacing) - 1e-9).ceil().max(1.0) as usize).collect();
    let coord = |a: usize, i: usize| min[a] + (max[a] - min[a]) * i as f64 / n[a] as f64;
    let mut pts = Vec::new();
    for k in 0..=n[2] {
        for j in 0..=n[1] {
            for i in 0..=n[0] {
                let on_side = i == 0 || i == n[0] || j == 0 || j == n[1];
                let on_floor = k == 0;
                let on_top = closed_top && k == n[2];
                if on_side || on_floor || on_top {
                    pts.push([coord(0, i), coord(1, j), coord(2, k)]);
                }
            }
        }
    }
    pts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open_box_has_floor_and_sides_once() {
        // 2 x 2 x 2 steps: 27 lattice points, minus the interior (1) and the open top's
        // interior (1) leaves 25.
        let p = sample_box_walls([0.0; 3], [2.0; 3], 1.0, false);
        assert_eq!(p.len(), 25);
        let p = sample_box_walls([0.0; 3], [2.0; 3], 1.0, true);
        assert_eq!(p.len(), 26);
    }
}
