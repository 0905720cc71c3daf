//! Triangle meshes as level sets: the exact
//! signed distance to the triangles, evaluated in a narrow band around the surface
//! through a bucket grid. The sign comes from the angle-weighted pseudonormal of the
//! closest feature (Baerentzen and Aanaes 2005), correct for closed, consistently
//! oriented meshes; beyond the band, from the parity of crossings of a ray along +x.
//! Open meshes have no inside: they get the unsigned distance, with a warning.

use super::level_set::{LevelSet, P3};
use std::collections::HashMap;

/// Why a triangle soup makes no mesh ([`TriMesh::weld`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeldError {
    /// No triangles at all.
    Empty,
    /// A face refers to a missing or non-finite vertex.
    MissingVertex,
    /// All vertices coincide.
    Coincident,
    /// Every triangle has zero area.
    ZeroArea,
}

impl WeldError {
    /// What is wrong, in words (for an error message that names the file).
    pub fn why(self) -> &'static str {
        match self {
            WeldError::Empty => "the mesh has no triangles",
            WeldError::MissingVertex => "a face refers to a missing or non-finite vertex",
            WeldError::Coincident => "all vertices coincide",
            WeldError::ZeroArea => "every triangle has zero area",
        }
    }
}

/// A welded triangle mesh.
#[derive(Debug, Clone)]
pub struct TriMesh {
    pub vertices: Vec<P3>,
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Total area.
    pub fn area(&self) -> f64 {
        self.triangles.iter().map(|t| self.normal_area(t).norm() / 2.0).sum()
    }
    fn normal_area(&self, t: &[u32; 3]) -> P3 {
        let [a, b, c] = t.map(|i| self.vertices[i as usize]);
        (b - a).cross(&(c - a))
    }
    /// Signed volume (positive when the triangles face outward).
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize]);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }
    /// Whether every edge is shared by exactly two triangles that traverse it in
    /// opposite directions (closed and consistently oriented).
    pub fn is_closed(&self) -> bool {
        let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &self.triangles {
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        directed.iter().all(|(&(a, b), &n)| n == 1 && directed.get(&(b, a)) == Some(&1))
    }
}

impl TriMesh {
    /// Welds coincident vertices of a triangle soup (STL stores each triangle's corners
    /// apart), drops triangles of zero area and turns a closed mesh's triangles to face
    /// outward. Returns the mesh and whether it is closed.
    pub fn weld(raw_v: &[P3], raw_t: &[[u32; 3]]) -> Result<(TriMesh, bool), WeldError> {
        if raw_t.is_empty() {
            return Err(WeldError::Empty);
        }
        if raw_t.iter().flatten().any(|&i| i as usize >= raw_v.len())
            || raw_v.iter().any(|v| !v.iter().all(|c| c.is_finite()))
        {
            return Err(WeldError::MissingVertex);
        }
        let (lo, hi) = raw_v
            .iter()
            .fold((P3::repeat(f64::INFINITY), P3::repeat(f64::NEG_INFINITY)), |(l, h), v| (l.inf(v), h.sup(v)));
        let diag = (hi - lo).norm();
        if !(diag > 0.0) {
            return Err(WeldError::Coincident);
        }
        let q = 1e-9 * diag;
        let mut index: HashMap<[i64; 3], u32> = HashMap::new();
        let mut vertices = Vec::new();
        let remap: Vec<u32> = raw_v
            .iter()
            .map(|v| {
                let key = [(v.x / q).round() as i64, (v.y / q).round() as i64, (v.z / q).round() as i64];
                *index.entry(key).or_insert_with(|| {
                    vertices.push(*v);
                    (vertices.len() - 1) as u32
                })
            })
            .collect();
        let mut mesh = TriMesh { vertices, triangles: Vec::new() };
        let min_area = 1e-14 * diag * diag;
        mesh.triangles = raw_t
            .iter()
            .map(|t| t.map(|i| remap[i as usize]))
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .filter(|t| mesh.normal_area(t).norm() > min_area)
            .collect();
        if mesh.triangles.is_empty() {
            return Err(WeldError::ZeroArea);
        }
        let closed = mesh.is_closed();
        if closed && mesh.volume() < 0.0 {
            for t in &mut mesh.triangles {
                t.swap(1, 2);
            }
        }
        Ok((mesh, closed))
    }
}

/// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5),
/// with the feature it lies on: 0 face, 1..=3 vertex a, b, c, 4..=6 edge ab, bc, ca.
fn closest_on_triangle(p: &P3, a: &P3, b: &P3, c: &P3) -> (P3, u8) {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (*a, 1);
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (*b, 2);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (a + ab * (d1 / (d1 - d3)), 4);
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (*c, 3);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (a + ac * (d2 / (d2 - d6)), 6);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))), 5);
    }
    let denom = 1.0 / (va + vb + vc);
    (a + ab * (vb * denom) + ac * (vc * denom), 0)
}

/// A mesh as a level set: exact distance within `band` of the surface.
pub struct MeshLevelSet {
    mesh: TriMesh,
    signed: bool,
    band: f64,
    lo: P3,
    hi: P3,
    cell: f64,
    dims: [usize; 3],
    /// Triangles overlapping each bucket (padded by the band).
    buckets: Vec<Vec<u32>>,
    face_n: Vec<P3>,
    /// Bounding box of each triangle, for pruning.
    tri_box: Vec<(P3, P3)>,
    vertex_n: Vec<P3>,
    edge_n: HashMap<(u32, u32), P3>,
}

impl MeshLevelSet {
    /// Level set of `mesh`, signed if `closed`, exact within `band` of the surface.
    pub fn new(mesh: TriMesh, closed: bool, band: f64) -> Self {
        let (lo, hi) = mesh
            .vertices
            .iter()
            .fold((P3::repeat(f64::INFINITY), P3::repeat(f64::NEG_INFINITY)), |(l, h), v| (l.inf(v), h.sup(v)));
        let (lo, hi) = (lo - P3::repeat(band), hi + P3::repeat(band));
        let ext = hi - lo;
        // Buckets of half the band, and no more than about 96^3 of them.
        let cell = (0.5 * band).max(ext.max() / 96.0);
        let dims = [0, 1, 2].map(|a| ((ext[a] / cell).ceil() as usize).max(1));
        let mut buckets = vec![Vec::new(); dims[0] * dims[1] * dims[2]];
        let cell_of = |x: f64, a: usize| (((x - lo[a]) / cell).floor().max(0.0) as usize).min(dims[a] - 1);
        let mut face_n = Vec::with_capacity(mesh.triangles.len());
        let mut vertex_n = vec![P3::zeros(); mesh.vertices.len()];
        let mut edge_n: HashMap<(u32, u32), P3> = HashMap::new();
        for (ti, t) in mesh.triangles.iter().enumerate() {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
            let n = (b - a).cross(&(c - a)).normalize();
            face_n.push(n);
            for k in 0..3 {
                let (i, j, l) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                let (p, q, r) = (mesh.vertices[i as usize], mesh.vertices[j as usize], mesh.vertices[l as usize]);
                let angle = (q - p).angle(&(r - p));
                vertex_n[i as usize] += n * angle;
                *edge_n.entry((i.min(j), i.max(j))).or_insert(P3::zeros()) += n;
            }
            let tlo = a.inf(&b).inf(&c) - P3::repeat(band);
            let thi = a.sup(&b).sup(&c) + P3::repeat(band);
            for z in cell_of(tlo.z, 2)..=cell_of(thi.z, 2) {
                for y in cell_of(tlo.y, 1)..=cell_of(thi.y, 1) {
                    for x in cell_of(tlo.x, 0)..=cell_of(thi.x, 0) {
                        buckets[x + dims[0] * (y + dims[1] * z)].push(ti as u32);
                    }
                }
            }
        }
        let tri_box = mesh
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
                (a.inf(&b).inf(&c), a.sup(&b).sup(&c))
            })
            .collect();
        MeshLevelSet { mesh, signed: closed, band, lo, hi, cell, dims, buckets, face_n, tri_box, vertex_n, edge_n }
    }

    /// Whether the distance is signed (the mesh is closed).
    pub fn is_signed(&self) -> bool {
        self.signed
    }

    /// The mesh.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    fn bucket(&self, p: &P3) -> Option<&Vec<u32>> {
        let mut c = [0usize; 3];
        for a in 0..3 {
            let f = ((p[a] - self.lo[a]) / self.cell).floor();
            if f < 0.0 || f >= self.dims[a] as f64 {
                return None;
            }
            c[a] = f as usize;
        }
        Some(&self.buckets[c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])])
    }

    /// Closest surface point within the band and the pseudonormal there.
    fn closest(&self, p: &P3) -> Option<(P3, P3)> {
        let mut best: Option<(f64, P3, P3)> = None;
        let mut best_d2 = self.band * self.band;
        for &ti in self.bucket(p)? {
            // Skip triangles whose bounding box is already farther than the best.
            let (blo, bhi) = &self.tri_box[ti as usize];
            let gap = (blo - p).sup(&(p - bhi)).sup(&P3::zeros());
            if gap.norm_squared() > best_d2 {
                continue;
            }
            let t = self.mesh.triangles[ti as usize];
            let [a, b, c] = t.map(|i| self.mesh.vertices[i as usize]);
            let (q, feature) = closest_on_triangle(p, &a, &b, &c);
            let d2 = (p - q).norm_squared();
            if d2 <= best_d2 && best.as_ref().is_none_or(|b| d2 < b.0) {
                best_d2 = d2;
                let n = match feature {
                    0 => self.face_n[ti as usize],
                    1..=3 => self.vertex_n[t[feature as usize - 1] as usize],
                    _ => {
                        let k = feature as usize - 4;
                        let (i, j) = (t[k], t[(k + 1) % 3]);
                        self.edge_n[&(i.min(j), i.max(j))]
                    }
                };
                best = Some((d2, q, n));
            }
        }
        best.filter(|b| b.0 <= self.band * self.band).map(|b| (b.1, b.2))
    }

    /// Inside test by the parity of crossings of the ray p + t (1, e1, e2), t > 0, with
    /// small irrational tilts that keep it off edges and vertices of regular meshes.
    fn inside_by_ray(&self, p: &P3) -> bool {
        let d = P3::new(1.0, 0.000_137_2, 0.000_071_9).normalize();
        let mut crossings = 0;
        for t in &self.mesh.triangles {
            let [a, b, c] = t.map(|i| self.mesh.vertices[i as usize]);
            let (e1, e2) = (b - a, c - a);
            let h = d.cross(&e2);
            let det = e1.dot(&h);
            if det.abs() < 1e-300 {
                continue;
            }
            let s = p - a;
            let u = s.dot(&h) / det;
            if !(0.0..=1.0).contains(&u) {
                continue;
            }
            let q = s.cross(&e1);
            let v = d.dot(&q) / det;
            if v < 0.0 || u + v > 1.0 {
                continue;
            }
            if e2.dot(&q) / det > 0.0 {
                crossings += 1;
            }
        }
        crossings % 2 == 1
    }
}

impl LevelSet for MeshLevelSet {
    fn phi(&self, p: &P3) -> f64 {
        match self.closest(p) {
            Some((q, n)) => {
                let d = (p - q).norm();
                if self.signed && (p - q).dot(&n) < 0.0 {
                    -d
                } else {
                    d
                }
            }
            // Beyond the band only |phi| >= band and the sign matter to the samplers.
            None => {
                if self.signed && self.inside_by_ray(p) {
                    -self.band
                } else {
                    self.band
                }
            }
        }
    }

    fn grad(&self, p: &P3) -> P3 {
        match self.closest(p) {
            Some((q, n)) => {
                let d = p - q;
                let len = d.norm();
                if len > 1e-12 * self.band {
                    let g = d / len;
                    if self.signed && d.dot(&n) < 0.0 {
                        -g
                    } else {
                        g
                    }
                } else {
                    n.normalize()
                }
            }
            None => P3::zeros(),
        }
    }

    fn bounds(&self) -> (P3, P3) {
        let b = P3::repeat(self.band);
        (self.lo + b, self.hi - b)
    }

    fn project(&self, p: P3, _tol: f64) -> Option<P3> {
        // The distance is exact: the projection onto the zero set is the closest point.
        self.closest(&p).map(|(q, _)| q)
    }
}
