//! What the unit tests of several stages share (host builds only).

use crate::math::Vec3;
use crate::types::{Light, Ray, Sphere, OCCLUDERS_ALL, OCCLUDERS_OWN};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;
use std::vec::Vec;

/// A small linear congruential stream in [0, 1): the same cases every run.
pub struct Lcg(pub u64);

impl Lcg {
    pub fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }

    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }

    /// A unit vector, near uniform over directions.
    pub fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                return v * (1.0 / l);
            }
        }
    }
}

/// The exchange of a simulated warp (or group of lanes): each lane puts its value in and
/// waits for the others, so the lanes run the collective calls in step as a warp's
/// would. A lane that waits long (the lanes made different calls) fails the test.
#[derive(Default)]
struct Exchange {
    state: Mutex<Round>,
    turn: Condvar,
}

/// One collective call: lanes arrive and put their values in, then leave with all of
/// them.
#[derive(Default)]
struct Round {
    arrived: u32,
    leaving: u32,
    values: [f32; 32],
}

/// One lane of `lanes` (at most 32) simulated on its own thread ([`on_lanes`]).
#[derive(Clone)]
pub struct SimLanes {
    pub lane: u32,
    pub lanes: u32,
    ex: Arc<Exchange>,
}

impl SimLanes {
    /// Every lane's `x`, by lane (those past `lanes` are 0).
    pub fn all(&self, x: f32) -> [f32; 32] {
        let wait = |g, until_not: &dyn Fn(&mut Round) -> bool| {
            let (g, timeout) = self
                .ex
                .turn
                .wait_timeout_while(g, Duration::from_secs(20), |r| until_not(r))
                .unwrap();
            assert!(!timeout.timed_out(), "lane {}: the lanes parted", self.lane);
            g
        };
        // The previous call's lanes leave before this one's arrive.
        let mut g = wait(self.ex.state.lock().unwrap(), &|r| r.leaving > 0);
        g.values[self.lane as usize] = x;
        g.arrived += 1;
        if g.arrived == self.lanes {
            (g.arrived, g.leaving) = (0, self.lanes);
            self.ex.turn.notify_all();
        }
        let mut g = wait(g, &|r| r.leaving == 0);
        let values = g.values;
        g.leaving -= 1;
        if g.leaving == 0 {
            self.ex.turn.notify_all();
        }
        values
    }

    /// Bit `l` set when lane `l` passes `pred`.
    pub fn ballot(&self, pred: bool) -> u32 {
        let v = self.all(if pred { 1.0 } else { 0.0 });
        (0..self.lanes as usize)
            .filter(|&l| v[l] != 0.0)
            .fold(0, |m, l| m | 1 << l)
    }
}

/// Runs `f(lane)` on `lanes` threads that share one simulated warp or group.
pub fn on_lanes<T: Send + 'static>(
    lanes: u32,
    f: impl Fn(&SimLanes) -> T + Send + Sync + 'static,
) -> Vec<T> {
    assert!((1..=32).contains(&lanes));
    let ex = Arc::new(Exchange::default());
    let f = Arc::new(f);
    let handles: Vec<_> = (0..lanes)
        .map(|lane| {
            let (f, w) = (
                f.clone(),
                SimLanes {
                    lane,
                    lanes,
                    ex: ex.clone(),
                },
            );
            std::thread::spawn(move || f(&w))
        })
        .collect();
    handles.into_iter().map(|h| h.join().unwrap()).collect()
}

/// A sphere of the test fields, in one material.
pub fn sphere(c: Vec3, r: f32) -> Sphere {
    Sphere {
        center: c.to_array(),
        radius: r,
        color: [0.5, 0.6, 0.7],
        alpha: 0.3,
        specular: 0.5,
        shininess: 16.0,
        transmission: 0.0,
        ior: 1.5,
    }
}

/// A field of spheres and lights in front of a camera, and the camera rays of an 8x4
/// block of pixels (a warp's packet), some of them dead.
pub fn field(seed: u64, lights: usize) -> (Vec<Sphere>, Vec<Light>, Vec<Ray>) {
    let mut rng = Lcg(seed);
    let spheres = (0..70)
        .map(|_| {
            let c = Vec3::new(
                rng.range(-4.0, 4.0),
                rng.range(-3.0, 3.0),
                rng.range(2.0, 12.0),
            );
            sphere(c, rng.range(0.2, 1.2))
        })
        .collect();
    let lights = (0..lights)
        .map(|k| Light {
            position: [
                rng.range(-8.0, 8.0),
                rng.range(2.0, 9.0),
                rng.range(-4.0, 6.0),
            ],
            occluders: if k == 1 { OCCLUDERS_OWN } else { OCCLUDERS_ALL },
            color: [0.5, 0.5, 0.5],
            _pad1: 0.0,
        })
        .collect();
    let (x0, y0) = (rng.range(-0.5, 0.5), rng.range(-0.4, 0.4));
    let rays = (0..32)
        .map(|l| {
            let d = Vec3::new(
                x0 + (l % 8) as f32 * 0.004,
                y0 + (l / 8) as f32 * 0.004,
                1.0,
            );
            Ray {
                origin: [0.0, 0.0, -2.0],
                alive: (l % 11 != 3) as u32,
                dir: d.normalize().to_array(),
                weight: 0.0,
            }
        })
        .collect();
    (spheres, lights, rays)
}
