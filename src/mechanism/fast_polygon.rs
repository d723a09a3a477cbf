//! A convex polygon for rapier with O(log n) support queries.
//!
//! parry's `ConvexPolygon` answers a support query (`local_support_feature`, the face of
//! a polygon–half-space contact) and its world AABB by scanning all its vertices, every
//! step: with the mechanism's lobe of 7 201 vertices that was 34 % of a run. A convex
//! polygon's edge normals increase monotonically around it, so the face whose normal is
//! nearest a direction is found by binary search on the normal angles; the support
//! vertex is one of that face's ends. The AABB is the local one (computed once)
//! transformed by the pose — conservative, which is all the broad phase needs (every
//! contact here is with a half-space, whose AABB is unbounded anyway).
//!
//! The faces, vertices and feature ids are exactly `ConvexPolygon`'s (tested against
//! its linear scan), so contact manifolds and their warm starts are unchanged.

use rapier2d_f64::parry::bounding_volume::{Aabb, BoundingSphere};
use rapier2d_f64::parry::mass_properties::MassProperties;
use rapier2d_f64::parry::math::{Pose, Real, Vector};
use rapier2d_f64::parry::query::{PointProjection, PointQuery, Ray, RayCast, RayIntersection};
use rapier2d_f64::parry::shape::{
    ConvexPolygon, FeatureId, PackedFeatureId, PolygonalFeature, PolygonalFeatureMap, Shape,
    ShapeType, SupportMap, TypedShape,
};

/// A convex polygon with binary-search support queries (module docs).
#[derive(Debug, Clone)]
pub struct FastPolygon {
    inner: ConvexPolygon,
    /// Outward normal angle of face i (edge i → i+1), unwrapped so that it increases.
    angle: Vec<f64>,
    local_aabb: Aabb,
    sphere: BoundingSphere,
}

impl FastPolygon {
    /// Wraps `poly` (its vertices counter-clockwise, as parry keeps them).
    pub fn new(poly: ConvexPolygon) -> Self {
        let mut angle: Vec<f64> = Vec::with_capacity(poly.normals().len());
        for n in poly.normals() {
            let mut a = n.y.atan2(n.x);
            if let Some(&prev) = angle.last() {
                while a < prev {
                    a += std::f64::consts::TAU;
                }
            }
            angle.push(a);
        }
        let local_aabb = poly.local_aabb();
        let sphere = poly.local_bounding_sphere();
        Self {
            inner: poly,
            angle,
            local_aabb,
            sphere,
        }
    }

    /// The wrapped polygon.
    pub fn polygon(&self) -> &ConvexPolygon {
        &self.inner
    }

    /// The face whose outward normal has the largest dot product with `dir`.
    pub fn best_face(&self, dir: Vector) -> usize {
        let n = self.angle.len();
        let a0 = self.angle[0];
        let a = a0 + (dir.y.atan2(dir.x) - a0).rem_euclid(std::f64::consts::TAU);
        let i = self.angle.partition_point(|&b| b < a);
        let normals = self.inner.normals();
        let (lo, hi) = ((i + n - 1) % n, i % n);
        // The nearer normal by angle is the larger dot; on a tie the lower index, as
        // the linear scan of ConvexPolygon picks the first maximum.
        let (dl, dh) = (normals[lo].dot(dir), normals[hi].dot(dir));
        if dh > dl || (dh == dl && hi < lo) {
            hi
        } else {
            lo
        }
    }
}

impl SupportMap for FastPolygon {
    fn local_support_point(&self, dir: Vector) -> Vector {
        let pts = self.inner.points();
        let i = self.best_face(dir);
        let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
        if b.dot(dir) > a.dot(dir) { b } else { a }
    }
}

impl PolygonalFeatureMap for FastPolygon {
    fn local_support_feature(&self, dir: Vector, out_feature: &mut PolygonalFeature) {
        let pts = self.inner.points();
        let i1 = self.best_face(dir);
        let i2 = (i1 + 1) % pts.len();
        *out_feature = PolygonalFeature {
            vertices: [pts[i1], pts[i2]],
            vids: [
                PackedFeatureId::vertex(i1 as u32 * 2),
                PackedFeatureId::vertex(i2 as u32 * 2),
            ],
            fid: PackedFeatureId::face(i1 as u32 * 2 + 1),
            num_vertices: 2,
        };
    }
}

impl PointQuery for FastPolygon {
    fn project_local_point(&self, pt: Vector, solid: bool) -> PointProjection {
        self.inner.project_local_point(pt, solid)
    }

    fn project_local_point_and_get_feature(&self, pt: Vector) -> (PointProjection, FeatureId) {
        self.inner.project_local_point_and_get_feature(pt)
    }
}

impl RayCast for FastPolygon {
    fn cast_local_ray_and_get_normal(
        &self,
        ray: &Ray,
        max_time_of_impact: Real,
        solid: bool,
    ) -> Option<RayIntersection> {
        self.inner
            .cast_local_ray_and_get_normal(ray, max_time_of_impact, solid)
    }
}

impl Shape for FastPolygon {
    fn compute_local_aabb(&self) -> Aabb {
        self.local_aabb
    }

    fn compute_local_bounding_sphere(&self) -> BoundingSphere {
        self.sphere
    }

    fn compute_aabb(&self, position: &Pose) -> Aabb {
        self.local_aabb.transform_by(position)
    }

    fn clone_dyn(&self) -> Box<dyn Shape> {
        Box::new(self.clone())
    }

    fn scale_dyn(&self, scale: Vector, _num_subdivisions: u32) -> Option<Box<dyn Shape>> {
        Some(Box::new(Self::new(self.inner.clone().scaled(scale)?)))
    }

    fn mass_properties(&self, density: Real) -> MassProperties {
        self.inner.mass_properties(density)
    }

    fn is_convex(&self) -> bool {
        true
    }

    fn shape_type(&self) -> ShapeType {
        ShapeType::Custom
    }

    fn as_typed_shape(&self) -> TypedShape<'_> {
        TypedShape::Custom(self)
    }

    fn ccd_thickness(&self) -> Real {
        self.local_aabb.half_extents().min_element()
    }

    fn ccd_angular_thickness(&self) -> Real {
        std::f64::consts::FRAC_PI_4
    }

    fn as_support_map(&self) -> Option<&dyn SupportMap> {
        Some(self as &dyn SupportMap)
    }

    fn as_polygonal_feature_map(&self) -> Option<(&dyn PolygonalFeatureMap, Real)> {
        Some((self as &dyn PolygonalFeatureMap, 0.0))
    }

    fn feature_normal_at_point(
        &self,
        _subshape: rapier2d_f64::parry::shape::SubShapeId,
        feature: FeatureId,
        _point: Vector,
    ) -> Option<Vector> {
        self.inner.feature_normal(feature)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn support_queries_equal_the_linear_scan() {
        // A 5 000-vertex ellipse-like polygon plus a square (few, large faces).
        for n in [4usize, 5_000] {
            let pts: Vec<Vector> = (0..n)
                .map(|k| {
                    let t = k as f64 * std::f64::consts::TAU / n as f64 + 0.1;
                    Vector::new(0.02 * t.cos() + 0.001, 0.012 * t.sin() - 0.003)
                })
                .collect();
            let poly = ConvexPolygon::from_convex_polyline_unmodified(pts).unwrap();
            let fast = FastPolygon::new(poly.clone());
            let (mut a, mut b) = (PolygonalFeature::default(), PolygonalFeature::default());
            for k in 0..20_011 {
                let t = k as f64 * 0.000_314_159 * 1.000_3 - 3.3;
                let dir = Vector::new(t.cos(), t.sin()) * (1.0 + (k % 7) as f64);
                poly.local_support_feature(dir, &mut a);
                fast.local_support_feature(dir, &mut b);
                assert_eq!(a.vertices, b.vertices, "n {n}, dir {dir:?}");
                assert_eq!(a.fid, b.fid);
                let (pa, pb) = (poly.local_support_point(dir), fast.local_support_point(dir));
                assert!(
                    (pa.dot(dir) - pb.dot(dir)).abs() < 1e-15,
                    "n {n}, dir {dir:?}"
                );
            }
            // The AABB contains the exact one.
            let pose = Pose::new(Vector::new(0.01, -0.02), 0.7);
            let (exact, cons) = (poly.aabb(&pose), fast.compute_aabb(&pose));
            assert!(cons.mins.x <= exact.mins.x && cons.mins.y <= exact.mins.y);
            assert!(cons.maxs.x >= exact.maxs.x && cons.maxs.y >= exact.maxs.y);
        }
    }
}
