//! The little vector algebra the stages need, and the two transcendental functions that
//! differ per target: the host uses std, the PTX build hardware instructions (so no
//! software libm call is left unresolved in the PTX).

use core::ops::{Add, Mul, Neg, Sub};

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3 {
    pub x: f32,
    pub y: f32,
    pub z: f32,
}

impl Vec3 {
    pub const ZERO: Vec3 = Vec3::new(0.0, 0.0, 0.0);

    #[inline(always)]
    pub const fn new(x: f32, y: f32, z: f32) -> Self {
        Vec3 { x, y, z }
    }
    #[inline(always)]
    pub fn from_array(a: [f32; 3]) -> Self {
        Vec3::new(a[0], a[1], a[2])
    }
    #[inline(always)]
    pub fn to_array(self) -> [f32; 3] {
        [self.x, self.y, self.z]
    }
    /// Fused on the GPU (see [`mul_add`]); summed x, y, z in that order, as WGSL's dot
    /// and the host's unfused form are, so the backends round alike.
    #[inline(always)]
    pub fn dot(self, o: Vec3) -> f32 {
        mul_add(self.z, o.z, mul_add(self.y, o.y, self.x * o.x))
    }
    /// self + o * s, fused on the GPU.
    #[inline(always)]
    pub fn mul_add(self, o: Vec3, s: f32) -> Vec3 {
        Vec3::new(
            mul_add(o.x, s, self.x),
            mul_add(o.y, s, self.y),
            mul_add(o.z, s, self.z),
        )
    }
    #[inline(always)]
    pub fn cross(self, o: Vec3) -> Vec3 {
        Vec3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }
    #[inline(always)]
    pub fn length_squared(self) -> f32 {
        self.dot(self)
    }
    #[inline(always)]
    pub fn length(self) -> f32 {
        sqrt(self.length_squared())
    }
    #[inline(always)]
    pub fn normalize(self) -> Vec3 {
        self * (1.0 / self.length())
    }
    #[inline(always)]
    pub fn mul_elem(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x * o.x, self.y * o.y, self.z * o.z)
    }
    #[inline(always)]
    pub fn max_abs_component(self) -> f32 {
        fmax(fmax(fabs(self.x), fabs(self.y)), fabs(self.z))
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    #[inline(always)]
    fn add(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}
impl Sub for Vec3 {
    type Output = Vec3;
    #[inline(always)]
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}
impl Mul<f32> for Vec3 {
    type Output = Vec3;
    #[inline(always)]
    fn mul(self, s: f32) -> Vec3 {
        Vec3::new(self.x * s, self.y * s, self.z * s)
    }
}
impl Neg for Vec3 {
    type Output = Vec3;
    #[inline(always)]
    fn neg(self) -> Vec3 {
        Vec3::new(-self.x, -self.y, -self.z)
    }
}

#[inline(always)]
pub fn fabs(x: f32) -> f32 {
    if x < 0.0 {
        -x
    } else {
        x
    }
}

/// max that ignores a NaN in `b` (like fmaxf): keeps the eps computation finite.
#[inline(always)]
pub fn fmax(a: f32, b: f32) -> f32 {
    if b > a {
        b
    } else {
        a
    }
}

#[inline(always)]
pub fn fmin(a: f32, b: f32) -> f32 {
    if b < a {
        b
    } else {
        a
    }
}

/// a * b + c. On the GPU one fused multiply-add (fma.rn: one rounding instead of two, so
/// never less accurate, and half the instructions; rustc emits mul.rn + add.rn otherwise,
/// which ptxas may not fuse). On the host two roundings: x86-64's baseline has no FMA
/// instruction and `f32::mul_add` would call a software fmaf. So the CPU and CUDA
/// backends differ in the last bits of a dot product, well inside the tolerance both are
/// held to against the f64 reference.
#[inline(always)]
pub fn mul_add(a: f32, b: f32, c: f32) -> f32 {
    #[cfg(target_os = "cuda")]
    {
        core::intrinsics::fmaf32(a, b, c)
    }
    #[cfg(not(target_os = "cuda"))]
    {
        a * b + c
    }
}

/// Correctly rounded square root (sqrt.rn.f32 on the GPU).
#[inline(always)]
pub fn sqrt(x: f32) -> f32 {
    #[cfg(target_os = "cuda")]
    {
        core::intrinsics::sqrtf32(x)
    }
    #[cfg(not(target_os = "cuda"))]
    {
        x.sqrt()
    }
}

/// x^y for x >= 0, y > 0 (the specular lobe). x <= 0 gives 0 on every backend, so the
/// backends agree where pow's definition differs (WGSL leaves pow(0, y) undefined).
#[inline(always)]
pub fn pow_nonneg(x: f32, y: f32) -> f32 {
    if x <= 0.0 {
        return 0.0;
    }
    #[cfg(target_os = "cuda")]
    {
        // PTX has no pow: 2^(y log2 x) with the hardware ex2/lg2 (about 2 ulp each).
        extern "C" {
            #[link_name = "llvm.nvvm.ex2.approx.f"]
            fn ex2(x: f32) -> f32;
            #[link_name = "llvm.nvvm.lg2.approx.f"]
            fn lg2(x: f32) -> f32;
        }
        // SAFETY: LLVM intrinsics without preconditions.
        unsafe { ex2(y * lg2(x)) }
    }
    #[cfg(not(target_os = "cuda"))]
    {
        x.powf(y)
    }
}

/// A vector of f64, for the sphere test of `--precision f64` (intersect's `*_f64`
/// functions): the buffers stay f32, and only the test's own arithmetic is widened.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DVec3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl DVec3 {
    #[inline(always)]
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        DVec3 { x, y, z }
    }
    /// Exact: every f32 is an f64.
    #[inline(always)]
    pub fn from_f32(a: [f32; 3]) -> Self {
        DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64)
    }
    /// Rounded to nearest f32.
    #[inline(always)]
    pub fn to_f32(self) -> [f32; 3] {
        [self.x as f32, self.y as f32, self.z as f32]
    }
    /// Summed x, y, z in that order, fused on the GPU, as [`Vec3::dot`].
    #[inline(always)]
    pub fn dot(self, o: DVec3) -> f64 {
        mul_add_f64(self.z, o.z, mul_add_f64(self.y, o.y, self.x * o.x))
    }
    /// self + o * s, fused on the GPU.
    #[inline(always)]
    pub fn mul_add(self, o: DVec3, s: f64) -> DVec3 {
        DVec3::new(
            mul_add_f64(o.x, s, self.x),
            mul_add_f64(o.y, s, self.y),
            mul_add_f64(o.z, s, self.z),
        )
    }
    #[inline(always)]
    pub fn length_squared(self) -> f64 {
        self.dot(self)
    }
    #[inline(always)]
    pub fn scale(self, s: f64) -> DVec3 {
        DVec3::new(self.x * s, self.y * s, self.z * s)
    }
}

impl Sub for DVec3 {
    type Output = DVec3;
    #[inline(always)]
    fn sub(self, o: DVec3) -> DVec3 {
        DVec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

/// [`mul_add`] in f64 (fma.rn.f64 on the GPU, two roundings on the host).
#[inline(always)]
pub fn mul_add_f64(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(target_os = "cuda")]
    {
        core::intrinsics::fmaf64(a, b, c)
    }
    #[cfg(not(target_os = "cuda"))]
    {
        a * b + c
    }
}

/// Correctly rounded f64 square root (sqrt.rn.f64 on the GPU).
#[inline(always)]
pub fn sqrt_f64(x: f64) -> f64 {
    #[cfg(target_os = "cuda")]
    {
        core::intrinsics::sqrtf64(x)
    }
    #[cfg(not(target_os = "cuda"))]
    {
        x.sqrt()
    }
}
