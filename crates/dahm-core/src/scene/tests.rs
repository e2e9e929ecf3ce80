//! The rasterisation against independent computations, and exact collision
//! against the grid and by hand.

use super::*;
use crate::frame::{Frame, Rot, Vector};
use crate::manipulator::Manipulator;
use crate::module::Module;
use crate::obstacle::Obstacles;
use crate::rng::SplitMix64;

const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

fn rot2(t: f64) -> Rot<2> {
    Rot::<2>::new(t.cos(), -t.sin(), t.sin(), t.cos())
}

fn rot3(w: [f64; 3]) -> Rot<3> {
    *nalgebra::Rotation3::from_scaled_axis(Vector::<3>::from(w)).matrix()
}

fn uniform(rng: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// The closed box of a cell, by the §4 layout.
fn cell_box<const D: usize>(idx: &[usize], n: usize, h: f64) -> (Vector<D>, Vector<D>) {
    let d = 2.0 * h / n as f64;
    (Vector::<D>::from_fn(|k, _| -h + idx[k] as f64 * d), Vector::<D>::from_fn(|k, _| -h + (idx[k] + 1) as f64 * d))
}

fn each_cell<const D: usize>(n: usize, mut f: impl FnMut(usize, &[usize])) {
    let total = n.pow(D as u32);
    for linear in 0..total {
        let mut idx = [0usize; D];
        let mut rest = linear;
        for k in (0..D).rev() {
            idx[k] = rest % n;
            rest /= n;
        }
        f(linear, &idx);
    }
}

/// Separating-axis test of an axis-aligned box and a rotated box.
fn sat<const D: usize>(lo: &Vector<D>, hi: &Vector<D>, pose: &Frame<D>, half: &Vector<D>) -> bool {
    let c = (lo + hi) / 2.0;
    let e = (hi - lo) / 2.0;
    let mut axes: Vec<Vector<D>> = (0..D).map(|k| Vector::<D>::from_fn(|i, _| f64::from(i == k))).collect();
    axes.extend((0..D).map(|k| pose.r.column(k).into_owned()));
    if D == 3 {
        for a in 0..3 {
            for b in 0..3 {
                let u = Vector::<3>::from_fn(|i, _| f64::from(i == a));
                let v = Vector::<3>::from_column_slice(pose.r.column(b).as_slice());
                let w = u.cross(&v);
                if w.norm() > 1e-9 {
                    axes.push(Vector::<D>::from_column_slice(w.as_slice()));
                }
            }
        }
    }
    axes.iter().all(|a| {
        let r1: f64 = (0..D).map(|k| e[k] * a[k].abs()).sum();
        let r2: f64 = (0..D).map(|k| half[k] * pose.r.column(k).dot(a).abs()).sum();
        (pose.b - c).dot(a).abs() <= r1 + r2 + 1e-12
    })
}

fn dist_to_box<const D: usize>(p: &Vector<D>, lo: &Vector<D>, hi: &Vector<D>) -> f64 {
    (p - p.sup(lo).inf(hi)).norm()
}

fn occupancy<const D: usize>(specs: Vec<ShapeSpec<D>>, n: usize, h: f64) -> Vec<bool>
where
    Geo<D>: Geometry<D>,
{
    Scene::new(specs, Frame::identity(), n, Some(h)).unwrap().grid().occupancy().to_vec()
}

fn check<const D: usize>(occ: &[bool], n: usize, h: f64, want: impl Fn(&Vector<D>, &Vector<D>) -> bool) {
    let mut wrong = Vec::new();
    each_cell::<D>(n, |linear, idx| {
        let (lo, hi) = cell_box::<D>(idx, n, h);
        if occ[linear] != want(&lo, &hi) {
            wrong.push((idx.to_vec(), occ[linear]));
        }
    });
    assert!(wrong.is_empty(), "{} cells differ, e.g. {:?}", wrong.len(), &wrong[..wrong.len().min(5)]);
}

#[test]
fn rotated_boxes_rasterise_as_the_separating_axis_test_says() {
    let mut rng = SplitMix64::new(5);
    for _ in 0..6 {
        let pose2 = Frame {
            r: rot2(uniform(&mut rng, 0.0, 6.0)),
            b: Vector::<2>::new(uniform(&mut rng, -0.5, 0.5), uniform(&mut rng, -0.5, 0.5)),
        };
        let half2 = Vector::<2>::new(uniform(&mut rng, 0.05, 0.4), uniform(&mut rng, 0.05, 0.4));
        let occ = occupancy(vec![ShapeSpec { kind: Kind::Box { half: half2 }, pose: pose2 }], 40, 1.0);
        check::<2>(&occ, 40, 1.0, |lo, hi| sat(lo, hi, &pose2, &half2));
        let w = [uniform(&mut rng, -2.0, 2.0), uniform(&mut rng, -2.0, 2.0), uniform(&mut rng, -2.0, 2.0)];
        let pose3 = Frame { r: rot3(w), b: Vector::<3>::new(uniform(&mut rng, -0.3, 0.3), 0.1, -0.2) };
        let half3 =
            Vector::<3>::new(uniform(&mut rng, 0.05, 0.4), uniform(&mut rng, 0.05, 0.4), uniform(&mut rng, 0.05, 0.4));
        let occ = occupancy(vec![ShapeSpec { kind: Kind::Box { half: half3 }, pose: pose3 }], 24, 1.0);
        check::<3>(&occ, 24, 1.0, |lo, hi| sat(lo, hi, &pose3, &half3));
    }
}

#[test]
fn an_aligned_box_touching_cell_faces_occupies_those_cells() {
    // n = 8, h = 1: faces at multiples of 0.25; the box [-0.25, 0.5]² touches
    // the cells beyond each face, which a closed box counts.
    let spec = ShapeSpec {
        kind: Kind::Box { half: Vector::<2>::new(0.375, 0.375) },
        pose: Frame { r: Rot::<2>::identity(), b: Vector::<2>::new(0.125, 0.125) },
    };
    let occ = occupancy(vec![spec], 8, 1.0);
    check::<2>(&occ, 8, 1.0, |lo, hi| lo[0] <= 0.5 && hi[0] >= -0.25 && lo[1] <= 0.5 && hi[1] >= -0.25);
    assert_eq!(occ.iter().filter(|&&o| o).count(), 25);
}

#[test]
fn balls_and_capsules_rasterise_by_their_distance() {
    let mut rng = SplitMix64::new(8);
    for _ in 0..5 {
        let c =
            Vector::<3>::new(uniform(&mut rng, -0.5, 0.5), uniform(&mut rng, -0.5, 0.5), uniform(&mut rng, -0.5, 0.5));
        let r = uniform(&mut rng, 0.05, 0.5);
        let occ =
            occupancy(vec![ShapeSpec { kind: Kind::Ball { center: c, radius: r }, pose: Frame::identity() }], 20, 1.0);
        check::<3>(&occ, 20, 1.0, |lo, hi| dist_to_box(&c, lo, hi) <= r);
        let (a, b) = (
            Vector::<2>::new(uniform(&mut rng, -0.8, 0.8), uniform(&mut rng, -0.8, 0.8)),
            Vector::<2>::new(uniform(&mut rng, -0.8, 0.8), 0.3),
        );
        let r = uniform(&mut rng, 0.02, 0.2);
        let occ =
            occupancy(vec![ShapeSpec { kind: Kind::Capsule { a, b, radius: r }, pose: Frame::identity() }], 50, 1.0);
        // The distance to a box is convex along the segment: ternary search.
        check::<2>(&occ, 50, 1.0, |lo, hi| {
            let f = |t: f64| dist_to_box(&(a + (b - a) * t), lo, hi);
            let (mut x, mut y) = (0.0, 1.0);
            for _ in 0..100 {
                let (m1, m2) = (x + (y - x) / 3.0, y - (y - x) / 3.0);
                if f(m1) < f(m2) {
                    y = m2
                } else {
                    x = m1
                }
            }
            f(x).min(f(0.0)).min(f(1.0)) <= r
        });
    }
}

fn cube_mesh(half: f64) -> (Vec<Vector<3>>, Vec<[u32; 3]>) {
    let v = (0..8)
        .map(|i| {
            Vector::<3>::new(
                if i & 1 == 1 { half } else { -half },
                if i & 2 == 2 { half } else { -half },
                if i & 4 == 4 { half } else { -half },
            )
        })
        .collect();
    // Outward faces of the cube on vertices 0..8 (bit 0 = x, 1 = y, 2 = z).
    let t = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    (v, t)
}

#[test]
fn a_mesh_rasterises_as_the_solid_it_encloses() {
    let (vertices, triangles) = cube_mesh(0.3);
    let pose = Frame { r: rot3([0.4, -0.7, 0.2]), b: Vector::<3>::new(0.1, -0.05, 0.2) };
    let occ = occupancy(
        vec![ShapeSpec { kind: Kind::Mesh { vertices: vertices.clone(), triangles: triangles.clone() }, pose }],
        32,
        1.0,
    );
    let half = Vector::<3>::new(0.3, 0.3, 0.3);
    check::<3>(&occ, 32, 1.0, |lo, hi| sat(lo, hi, &pose, &half));
    // Inward triangles are the same solid; an open mesh is an error.
    let inward: Vec<_> = triangles.iter().map(|&[a, b, c]| [a, c, b]).collect();
    let flipped = occupancy(
        vec![ShapeSpec { kind: Kind::Mesh { vertices: vertices.clone(), triangles: inward }, pose }],
        32,
        1.0,
    );
    assert_eq!(flipped, occ);
    let open = ShapeSpec { kind: Kind::Mesh { vertices, triangles: triangles[1..].to_vec() }, pose };
    assert!(Scene::new(vec![open], Frame::identity(), 32, Some(1.0)).is_err());
}

#[test]
fn a_tiny_mesh_inside_one_cell_occupies_it() {
    let (vertices, triangles) = cube_mesh(0.01);
    let pose = Frame { r: Rot::<3>::identity(), b: Vector::<3>::new(0.125, 0.125, 0.125) };
    let occ = occupancy(vec![ShapeSpec { kind: Kind::Mesh { vertices, triangles }, pose }], 8, 1.0);
    assert_eq!(occ.iter().filter(|&&o| o).count(), 1);
}

#[test]
fn a_non_convex_polygon_is_the_union_of_its_parts() {
    // An L: [-0.5, 0.5] x [-0.5, -0.1] and [-0.5, -0.1] x [-0.5, 0.5], clockwise.
    let l: Vec<Vector<2>> = [(-0.5, -0.5), (-0.5, 0.5), (-0.1, 0.5), (-0.1, -0.1), (0.5, -0.1), (0.5, -0.5)]
        .iter()
        .map(|&(x, y)| Vector::<2>::new(x, y))
        .collect();
    let pose = Frame { r: rot2(0.3), b: Vector::<2>::new(0.05, 0.1) };
    let occ = occupancy(vec![ShapeSpec { kind: Kind::Polygon { points: l }, pose }], 64, 1.0);
    let parts = [
        (Vector::<2>::new(0.0, -0.3), Vector::<2>::new(0.5, 0.2)),
        (Vector::<2>::new(-0.3, 0.0), Vector::<2>::new(0.2, 0.5)),
    ];
    check::<2>(&occ, 64, 1.0, |lo, hi| {
        parts.iter().any(|(c, half)| sat(lo, hi, &Frame { r: pose.r, b: pose.apply(c) }, half))
    });
    let bowtie: Vec<Vector<2>> =
        [(0.0, 0.0), (1.0, 1.0), (1.0, 0.0), (0.0, 1.0)].iter().map(|&(x, y)| Vector::<2>::new(x, y)).collect();
    assert!(Scene::new(
        vec![ShapeSpec { kind: Kind::Polygon { points: bowtie }, pose }],
        Frame::identity(),
        8,
        Some(1.0)
    )
    .is_err());
}

#[test]
fn the_base_pose_moves_the_shapes_into_the_base_frame() {
    let ball = |c: Vector<2>| ShapeSpec { kind: Kind::Ball { center: c, radius: 0.2 }, pose: Frame::identity() };
    let base = Frame { r: rot2(std::f64::consts::FRAC_PI_2), b: Vector::<2>::new(1.0, 0.0) };
    // World (1, 0.5) is base (0.5, 0) when the base stands at (1, 0) turned by 90°.
    let moved = Scene::new(vec![ball(Vector::<2>::new(1.0, 0.5))], base, 20, Some(1.0)).unwrap();
    let here = Scene::new(vec![ball(Vector::<2>::new(0.5, 0.0))], Frame::identity(), 20, Some(1.0)).unwrap();
    assert_eq!(moved.grid().occupancy(), here.grid().occupancy());
}

fn distance_to_convex_polygon(p: &Vector<2>, poly: &[Vector<2>]) -> f64 {
    // Inside (same side of every edge of the counter-clockwise hull) is 0.
    let hull = {
        let mut pts = poly.to_vec();
        pts.sort_by(|a, b| a.as_slice().partial_cmp(b.as_slice()).unwrap());
        let cross = |o: &Vector<2>, a: &Vector<2>, b: &Vector<2>| (a - o).perp(&(b - o));
        let mut h: Vec<Vector<2>> = Vec::new();
        for pass in 0..2 {
            let start = h.len();
            let seq: Vec<_> = if pass == 0 { pts.clone() } else { pts.iter().rev().cloned().collect() };
            for q in seq {
                while h.len() >= start + 2 && cross(&h[h.len() - 2], &h[h.len() - 1], &q) <= 0.0 {
                    h.pop();
                }
                h.push(q);
            }
            h.pop();
        }
        h
    };
    let k = hull.len();
    let inside = (0..k).all(|i| (hull[(i + 1) % k] - hull[i]).perp(&(p - hull[i])) >= 0.0);
    if inside {
        return 0.0;
    }
    (0..k)
        .map(|i| {
            let (a, b) = (hull[i], hull[(i + 1) % k]);
            let t = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
            (p - (a + (b - a) * t)).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn exact_collision_is_the_body_against_the_shape() {
    let m = Manipulator::repeat(Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap(), 10).unwrap();
    let mut rng = SplitMix64::new(11);
    let (c, r) = (Vector::<2>::new(0.1, 0.45), 0.08);
    let scene = Scene::new(
        vec![ShapeSpec { kind: Kind::Ball { center: c, radius: r }, pose: Frame::identity() }],
        Frame::identity(),
        40,
        Some(1.0),
    )
    .unwrap();
    let (mut exact_hits, mut grid_only) = (0, 0);
    for _ in 0..300 {
        let config: Vec<usize> = (0..10).map(|_| rng.below(8)).collect();
        let frames = m.module_frames(&config);
        let meets: Vec<bool> = (0..10)
            .map(|i| {
                let corners: Vec<_> = m.modules()[i].corners()[config[i]].iter().map(|p| frames[i].apply(p)).collect();
                distance_to_convex_polygon(&c, &corners) <= r
            })
            .collect();
        let by_hand = meets.iter().position(|&hit| hit);
        let exact = scene.first_collision(&m, &config);
        assert_eq!(exact, by_hand, "{config:?}");
        // Every module, past the first collision too.
        assert_eq!(crate::obstacle::obstacle_contacts(&scene, &m, &config), meets, "{config:?}");
        assert_eq!(scene.penalty(&m, &config) == 0.0, exact.is_none());
        // The grid is conservative and the module area holds the body.
        let grid = scene.grid().first_collision(&m, &config);
        if let Some(e) = exact {
            assert!(grid.is_some_and(|g| g <= e));
            exact_hits += 1;
        } else if grid.is_some() {
            grid_only += 1;
        }
    }
    assert!(exact_hits > 10 && grid_only > 10, "{exact_hits} exact, {grid_only} grid only");
}

#[test]
fn exact_collision_in_3d_agrees_with_the_grid_bound() {
    let m = Manipulator::repeat(Module::rps(0.05, 0.05, [&S, &S, &S]).unwrap(), 8).unwrap();
    let (vertices, triangles) = cube_mesh(0.1);
    let pose = Frame { r: rot3([0.3, 0.2, -0.5]), b: Vector::<3>::new(0.05, -0.02, 0.45) };
    let scene = Scene::new(
        vec![ShapeSpec { kind: Kind::Mesh { vertices, triangles }, pose }],
        Frame::identity(),
        32,
        Some(1.0),
    )
    .unwrap();
    let mut rng = SplitMix64::new(3);
    let mut hits = 0;
    for _ in 0..200 {
        let config: Vec<usize> = (0..8).map(|_| rng.below(8)).collect();
        let exact = scene.first_collision(&m, &config);
        if let Some(e) = exact {
            assert!(scene.grid().first_collision(&m, &config).is_some_and(|g| g <= e));
            hits += 1;
        }
        assert_eq!(scene.penalty(&m, &config) == 0.0, exact.is_none());
    }
    assert!(hits > 5, "{hits}");
}
