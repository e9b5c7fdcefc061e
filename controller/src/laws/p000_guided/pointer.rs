//! The pointer (000 Sec. 2.2, Fig. 7): the direction in which the user should push now. The
//! forces that satisfy eq. (1) for the motion signs (s1, s2) form a cone, the intersection of
//! the half-planes s_n j_n . F > 0 (j_n: column n of J, since tau = J^T F); the paper's
//! Table 2 regions. The pointer is its bisector, the direction with the most room for a
//! hand's error on either side.

use arm_model::{Mat2, Vec2};

fn perp(v: Vec2) -> Vec2 {
    Vec2::new(-v[1], v[0])
}

/// The unit push direction for joint-motion signs `sigma` at Jacobian `j`: the bisector of
/// the cone {F : sigma_n (J^T F)_n > 0}. With one joint still (sigma = 0) the half-plane's
/// centre; with none moving, or a degenerate cone, zero (no pointer).
pub fn cone_pointer(j: &Mat2, sigma: [f64; 2]) -> Vec2 {
    let cols = [
        Vec2::new(j[(0, 0)], j[(1, 0)]),
        Vec2::new(j[(0, 1)], j[(1, 1)]),
    ];
    let moving: Vec2 = Vec2::new(sigma[0], sigma[1]);
    match (moving[0] != 0.0, moving[1] != 0.0) {
        (false, false) => Vec2::zeros(),
        (true, false) => unit(cols[0] * moving[0]),
        (false, true) => unit(cols[1] * moving[1]),
        (true, true) => {
            // Edge of half-plane n: the boundary ray perpendicular to j_n that lies inside the
            // other half-plane.
            let edge = |n: usize, m: usize| {
                let r = perp(cols[n]);
                if moving[m] * cols[m].dot(&r) >= 0.0 {
                    unit(r)
                } else {
                    -unit(r)
                }
            };
            unit(edge(0, 1) + edge(1, 0))
        }
    }
}

fn unit(v: Vec2) -> Vec2 {
    let n = v.norm();
    if n > 1e-12 {
        v / n
    } else {
        Vec2::zeros()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pointer_lies_inside_the_cone_for_every_sign_pattern() {
        let j = Mat2::new(-0.3, -0.4, 0.55, 0.1);
        for s in [[1.0, 1.0], [1.0, -1.0], [-1.0, -1.0], [-1.0, 1.0]] {
            let p = cone_pointer(&j, s);
            let tau = j.transpose() * p;
            assert!((p.norm() - 1.0).abs() < 1e-12);
            assert!(s[0] * tau[0] > 0.0 && s[1] * tau[1] > 0.0, "{s:?}: {tau:?}");
            // The bisector: equal angles to both edges, i.e. equal normalised margins.
            let m0 = s[0] * tau[0] / j.column(0).norm();
            let m1 = s[1] * tau[1] / j.column(1).norm();
            assert!((m0 - m1).abs() < 1e-12, "{m0} {m1}");
        }
        assert_eq!(cone_pointer(&j, [0.0, 0.0]), Vec2::zeros());
        let one = cone_pointer(&j, [0.0, -1.0]);
        assert!((one - Vec2::new(0.4, -0.1).normalize()).norm() < 1e-12);
    }
}
