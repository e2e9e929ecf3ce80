//! Tests of switching: the transitions and their bounds, and swept tests
//! checked against dense sampling with the ordinary zero-margin tests.
//!
//! Debug builds sample less densely than release builds (`cargo test
//! --release` runs the counts the documentation states).

mod cost;
mod sweep;
mod transition;

use std::f64::consts::PI;

use crate::error::{Error, Result};
use crate::frame::{Frame, Rot, Vector};
use crate::grid::ObstacleGrid;
use crate::manipulator::Manipulator;
use crate::module::Module;
use crate::obstacle::{Avoid, Met, Obstacles};
use crate::rng::SplitMix64;
use crate::scene::{Kind, Scene, ShapeSpec};

pub(super) const S: [f64; 2] = [1.0 / 20.0, 1.5 / 20.0];

/// Dense samples per switch called free: 10⁴ in release builds.
pub(super) const DENSE: usize = cases(10_000, 150);

/// `release` cases in release builds, `debug` in debug builds (whose parry
/// and Newton steps are some 50 times slower).
pub(super) const fn cases(release: usize, debug: usize) -> usize {
    if cfg!(debug_assertions) {
        debug
    } else {
        release
    }
}

pub(super) fn uniform(rng: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

pub(super) fn paper_vgt() -> Module<2> {
    Module::vgt(1.0 / 20.0, &S, &S, &S).unwrap()
}

pub(super) fn paper_rps() -> Module<3> {
    Module::rps(1.0 / 20.0, 1.0 / 20.0, [&S, &S, &S]).unwrap()
}

/// A VGT module of random link and states (two or three per actuator) that
/// assembles in every configuration.
pub(super) fn random_vgt(rng: &mut SplitMix64) -> Module<2> {
    loop {
        let w = uniform(rng, 0.03, 0.07);
        let mut states = || (0..2 + rng.below(2)).map(|_| w * uniform(rng, 0.6, 2.0)).collect::<Vec<f64>>();
        let (ad, ac, bc) = (states(), states(), states());
        if let Ok(m) = Module::vgt(w, &ad, &ac, &bc) {
            return m;
        }
    }
}

/// A 3-RPS module of random radii and leg states that assembles in every configuration.
pub(super) fn random_rps(rng: &mut SplitMix64) -> Module<3> {
    loop {
        let a = uniform(rng, 0.04, 0.06);
        let b = a * uniform(rng, 0.7, 1.2);
        let mut legs = || vec![a * uniform(rng, 0.8, 1.2), a * uniform(rng, 1.3, 1.8)];
        let (l1, l2, l3) = (legs(), legs(), legs());
        if let Ok(m) = Module::rps(a, b, [&l1, &l2, &l3]) {
            return m;
        }
    }
}

pub(super) fn rot2(q: f64) -> Rot<2> {
    Rot::<2>::new(q.cos(), -q.sin(), q.sin(), q.cos())
}

pub(super) fn rot3(w: [f64; 3]) -> Rot<3> {
    *nalgebra::Rotation3::from_scaled_axis(Vector::<3>::from(w)).matrix()
}

/// A planar revolute link of length `len`: configuration j turns by
/// `angles[j]` about the base, then reaches along y; corners a thin box.
pub(super) fn planar_link(len: f64, angles: &[f64]) -> Module<2> {
    let (frames, corners) = angles
        .iter()
        .map(|&q| {
            let r = rot2(q);
            let at = |x: f64, y: f64| r * Vector::<2>::new(x, y);
            let w = 0.2 * len;
            (Frame { r, b: at(0.0, len) }, vec![at(-w, 0.0), at(w, 0.0), at(w, len), at(-w, len)])
        })
        .unzip();
    Module::from_table(frames, corners).unwrap()
}

/// A spatial revolute link: configuration j turns by `angles[j]` about the
/// axis `axis` through the base, then reaches along z; corners a thin prism.
pub(super) fn spatial_link(len: f64, axis: [f64; 3], angles: &[f64]) -> Module<3> {
    let n = Vector::<3>::from(axis).normalize();
    let (frames, corners) = angles
        .iter()
        .map(|&q| {
            let r = rot3((n * q).into());
            let w = 0.2 * len;
            let local = [[-w, -w, 0.0], [w, -w, 0.0], [0.0, w, 0.0], [-w, -w, len], [w, -w, len], [0.0, w, len]];
            let corners = local.iter().map(|p| r * Vector::<3>::from(*p)).collect();
            (Frame { r, b: r * Vector::<3>::new(0.0, 0.0, len) }, corners)
        })
        .unzip();
    Module::from_table(frames, corners).unwrap()
}

/// A random configuration of runs of equal configurations (runs of a
/// turning configuration fold the chain onto itself).
pub(super) fn runs<const D: usize>(m: &Manipulator<D>, rng: &mut SplitMix64, longest: usize) -> Vec<usize> {
    let mut config = Vec::new();
    while config.len() < m.n_modules() {
        let j = rng.below(m.modules()[config.len()].n_configs());
        for _ in 0..1 + rng.below(longest) {
            config.push(j);
        }
    }
    config.truncate(m.n_modules());
    config
}

/// A random grid of `n` cells per axis on `[-h, h]^D`: random boxes of
/// cells, none within a fifth of h of the base.
pub(super) fn random_grid<const D: usize>(rng: &mut SplitMix64, n: usize, h: f64, boxes: usize) -> ObstacleGrid<D> {
    let mut occ = vec![false; n.pow(D as u32)];
    for _ in 0..boxes {
        let lo: [usize; D] = std::array::from_fn(|_| rng.below(n));
        let size: [usize; D] = std::array::from_fn(|_| 1 + rng.below(3));
        for t in 0..size.iter().product::<usize>() {
            let mut rest = t;
            let mut idx = lo;
            for k in (0..D).rev() {
                idx[k] += rest % size[k];
                rest /= size[k];
            }
            let near_base = idx.iter().all(|&i| (i as f64 + 0.5 - n as f64 / 2.0).abs() < 0.2 * n as f64 / 2.0 + 1.0);
            if idx.iter().all(|&i| i < n) && !near_base {
                occ[idx.iter().fold(0, |acc, &i| acc * n + i)] = true;
            }
        }
    }
    ObstacleGrid::new(occ, n, h).unwrap()
}

/// A random scene of boxes, balls and polygons (2D) or meshes (3D) within
/// `[-h, h]^D`, none centred
/// within a fifth of h of the base.
pub(super) fn random_scene<const D: usize>(rng: &mut SplitMix64, h: f64, count: usize, size: f64) -> Scene<D>
where
    crate::scene::Geo<D>: crate::scene::Geometry<D>,
{
    let specs = (0..count)
        .map(|k| {
            let centre = loop {
                let c = Vector::<D>::from_fn(|_, _| uniform(rng, -h, h));
                if c.norm() > 0.2 * h + size {
                    break c;
                }
            };
            let pose = if D == 2 {
                let r = rot2(uniform(rng, -PI, PI));
                Frame { r: Rot::<D>::from_fn(|i, j| r[(i, j)]), b: centre }
            } else {
                let r = rot3([uniform(rng, -2.0, 2.0), uniform(rng, -2.0, 2.0), uniform(rng, -2.0, 2.0)]);
                Frame { r: Rot::<D>::from_fn(|i, j| r[(i, j)]), b: centre }
            };
            let s = uniform(rng, 0.3, 1.0) * size;
            let kind = match k % 3 {
                0 => Kind::Box { half: Vector::<D>::from_fn(|_, _| uniform(rng, 0.2, 1.0) * size) },
                1 => Kind::Ball { center: Vector::<D>::zeros(), radius: s },
                // A non-convex polygon (2D) or a closed mesh (3D), whose exact tests differ.
                _ if D == 2 => Kind::Polygon {
                    points: [[0.0, 0.0], [2.0, 0.0], [2.0, 0.6], [0.6, 0.6], [0.6, 2.0], [0.0, 2.0]]
                        .iter()
                        .map(|p| Vector::<D>::from_fn(|i, _| (p[i] - 0.8) * s))
                        .collect(),
                },
                _ => {
                    let corner = |i: usize| Vector::<D>::from_fn(|k, _| if i >> k & 1 == 1 { s } else { -s });
                    let faces = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
                    Kind::Mesh {
                        vertices: (0..8).map(corner).collect(),
                        triangles: faces.iter().flat_map(|f| [[f[0], f[1], f[2]], [f[0], f[2], f[3]]]).collect(),
                    }
                }
            };
            ShapeSpec { kind, pose }
        })
        .collect();
    // The exact test does not use the scene's grid: a coarse one is cheap to rasterise.
    Scene::new(specs, Frame::identity(), 8, Some(h)).unwrap()
}

/// Retries a computation that a concurrent test's Ctrl-C request (the stop
/// flag is process-wide) interrupted.
pub(super) fn uninterrupted<T>(mut f: impl FnMut() -> Result<T>) -> T {
    loop {
        match f() {
            Err(Error::Interrupted) => std::thread::yield_now(),
            other => return other.unwrap(),
        }
    }
}

/// The first of `n` evenly spaced instants of the step at which the chain
/// collides by the ordinary zero-margin tests ([`super::dense_collision`]).
pub(super) fn dense_collision<const D: usize, O: Obstacles<D> + ?Sized>(
    m: &Manipulator<D>,
    avoid: &Avoid<'_, D, O>,
    config: &[usize],
    switches: &[(usize, usize)],
    n: usize,
) -> Option<(f64, usize, Met)> {
    super::dense_collision(m, avoid, config, switches, n).unwrap()
}
