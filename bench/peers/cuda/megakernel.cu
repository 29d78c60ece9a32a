// A CUDA C++ peer of strata: SPEC Algorithm 1 as one kernel per frame.
//
//   nvcc -O3 -arch=sm_90 -o megakernel megakernel.cu
//   ./megakernel SCENE.txt OUT.pfm OUT.json RENDERS WARMUP
//
// SCENE.txt is `strata export`'s text (host/src/bench/peer_scene.rs). One thread per
// pixel follows its ray through every bounce, accumulating forward: the colour gains
// w (1 - alpha) local at each hit and w shrinks by alpha, which is the layered unwind
// written front to back. The spheres sit in shared memory (global memory when they do
// not fit), the roots are strata's (Ray Tracing Gems ch. 7), shadow rays stop at the
// first blocker, and secondary rays start from SPEC's offset origin. Times: CUDA events
// around the kernel (device_ms) and the host clock around kernel plus read-back (wall_ms).
#include <cuda_runtime.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#define CK(x)                                                                      \
  do {                                                                             \
    cudaError_t e_ = (x);                                                          \
    if (e_ != cudaSuccess) {                                                       \
      fprintf(stderr, "megakernel: %s: %s\n", #x, cudaGetErrorString(e_));         \
      exit(1);                                                                     \
    }                                                                              \
  } while (0)

struct Sphere { float cx, cy, cz, r, cr, cg, cb, alpha, spec, shin; };
struct Light { float px, py, pz, cr, cg, cb; };
struct Params {
  int w, h, bounces, nspheres, nlights, use_shared;
  float3 origin, fwd, right, up, background, ambient;
  float tan_half_fov, aspect;
};

__device__ __forceinline__ float3 mk(float x, float y, float z) { return make_float3(x, y, z); }
__device__ __forceinline__ float3 operator+(float3 a, float3 b) { return mk(a.x + b.x, a.y + b.y, a.z + b.z); }
__device__ __forceinline__ float3 operator-(float3 a, float3 b) { return mk(a.x - b.x, a.y - b.y, a.z - b.z); }
__device__ __forceinline__ float3 operator-(float3 a) { return mk(-a.x, -a.y, -a.z); }
__device__ __forceinline__ float3 operator*(float3 a, float s) { return mk(a.x * s, a.y * s, a.z * s); }
__device__ __forceinline__ float3 mul(float3 a, float3 b) { return mk(a.x * b.x, a.y * b.y, a.z * b.z); }
__device__ __forceinline__ float dot(float3 a, float3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
__device__ __forceinline__ float3 normalize(float3 v) { return v * (1.0f / sqrtf(dot(v, v))); }

// strata's intersect::sphere_t: the smallest t > 0, or +inf.
__device__ __forceinline__ float sphere_t(float3 o, float3 d, const Sphere& s) {
  float3 f = o - mk(s.cx, s.cy, s.cz);
  float b = dot(f, d);
  float r2 = s.r * s.r;
  float3 perp = f - d * b;
  float disc = r2 - dot(perp, perp);
  if (!(disc >= 0.0f)) return INFINITY;  // also NaN
  float root = sqrtf(disc);
  float q = b >= 0.0f ? -(b + root) : -(b - root);
  float t0 = (dot(f, f) - r2) / q, t1 = q;
  float lo = t0 < t1 ? t0 : t1, hi = t0 < t1 ? t1 : t0;
  return lo > 0.0f ? lo : (hi > 0.0f ? hi : INFINITY);
}

// SPEC's secondary-ray origin: p + n eps, eps relative to the point's magnitude.
__device__ __forceinline__ float3 offset_origin(float3 p, float3 n) {
  float m = fmaxf(1.0f, fmaxf(fabsf(p.x), fmaxf(fabsf(p.y), fabsf(p.z))));
  return p + n * (1e-4f * m);
}

__global__ void render(Params p, const Sphere* __restrict__ gs, const Light* __restrict__ lights,
                       float3* __restrict__ out) {
  extern __shared__ Sphere shared[];
  const Sphere* S = gs;
  if (p.use_shared) {
    int tid = threadIdx.y * blockDim.x + threadIdx.x, nt = blockDim.x * blockDim.y;
    for (int i = tid; i < p.nspheres; i += nt) shared[i] = gs[i];
    __syncthreads();  // every thread reaches this, the ones outside the image too
    S = shared;
  }
  int px = blockIdx.x * blockDim.x + threadIdx.x, py = blockIdx.y * blockDim.y + threadIdx.y;
  if (px >= p.w || py >= p.h) return;
  float sx = (2.0f * ((float)px + 0.5f) / (float)p.w - 1.0f) * p.aspect * p.tan_half_fov;
  float sy = (1.0f - 2.0f * ((float)py + 0.5f) / (float)p.h) * p.tan_half_fov;
  float3 o = p.origin, d = normalize(p.fwd + p.right * sx + p.up * sy);
  float3 color = mk(0.f, 0.f, 0.f);
  float w = 1.0f;
  for (int k = 0; k <= p.bounces; ++k) {
    float best = INFINITY;
    int hit = -1;
    for (int i = 0; i < p.nspheres; ++i) {
      float t = sphere_t(o, d, S[i]);
      if (t < best) { best = t; hit = i; }
    }
    if (hit < 0) { color = color + p.background * w; break; }
    const Sphere s = S[hit];
    float3 c = mk(s.cx, s.cy, s.cz), col = mk(s.cr, s.cg, s.cb);
    float3 point = o + d * best;
    float3 n = (point - c) * (1.0f / s.r);
    if (dot(n, d) > 0.0f) n = -n;
    float3 from = offset_origin(point, n), v = -d;
    float3 local = mul(col, p.ambient);
    for (int j = 0; j < p.nlights; ++j) {
      float3 lp = mk(lights[j].px, lights[j].py, lights[j].pz);
      float3 lc = mk(lights[j].cr, lights[j].cg, lights[j].cb);
      float3 to = lp - from;
      float dist = sqrtf(dot(to, to));
      float3 sd = to * (1.0f / dist);
      bool blocked = false;
      for (int i = 0; i < p.nspheres && !blocked; ++i) blocked = sphere_t(from, sd, S[i]) < dist;
      if (blocked) continue;
      float3 l = normalize(lp - point);
      local = local + mul(col, lc) * fmaxf(0.0f, dot(n, l));
      if (s.spec > 0.0f) {
        float3 half = l + v;
        if (dot(half, half) > 0.0f) {
          float nh = dot(n, normalize(half));
          if (nh > 0.0f) local = local + lc * (s.spec * powf(nh, s.shin));
        }
      }
    }
    color = color + local * (w * (1.0f - s.alpha));
    if (s.alpha == 0.0f || k == p.bounces) break;  // nothing after weighs anything
    w *= s.alpha;
    o = from;
    d = normalize(d - n * (2.0f * dot(d, n)));
  }
  out[py * p.w + px] = color;
}

static std::vector<float> floats(std::istringstream& in, int n, const char* what) {
  std::vector<float> v(n);
  for (int i = 0; i < n; ++i)
    if (!(in >> v[i])) { fprintf(stderr, "megakernel: bad %s line\n", what); exit(1); }
  return v;
}

int main(int argc, char** argv) {
  if (argc != 6) { fprintf(stderr, "usage: megakernel SCENE.txt OUT.pfm OUT.json RENDERS WARMUP\n"); return 2; }
  int renders = atoi(argv[4]), warmup = atoi(argv[5]);
  std::ifstream file(argv[1]);
  if (!file) { fprintf(stderr, "megakernel: cannot read %s\n", argv[1]); return 1; }
  Params p = {};
  std::vector<Sphere> spheres;
  std::vector<Light> lights;
  std::string line, key;
  std::getline(file, line);
  if (line != "strata-scene 1") { fprintf(stderr, "megakernel: %s: not a strata-scene 1 file\n", argv[1]); return 1; }
  while (std::getline(file, line)) {
    std::istringstream in(line);
    if (!(in >> key)) continue;
    if (key == "image") in >> p.w >> p.h;
    else if (key == "bounces") in >> p.bounces;
    else if (key == "camera") {
      auto c = floats(in, 14, "camera");
      p.origin = make_float3(c[0], c[1], c[2]); p.fwd = make_float3(c[3], c[4], c[5]);
      p.right = make_float3(c[6], c[7], c[8]); p.up = make_float3(c[9], c[10], c[11]);
      p.tan_half_fov = c[12]; p.aspect = c[13];
    } else if (key == "background") { auto c = floats(in, 3, "background"); p.background = make_float3(c[0], c[1], c[2]); }
    else if (key == "ambient") { auto c = floats(in, 3, "ambient"); p.ambient = make_float3(c[0], c[1], c[2]); }
    else if (key == "lights" || key == "spheres") {
      int n = 0; in >> n;
      for (int i = 0; i < n && std::getline(file, line); ++i) {
        std::istringstream row(line);
        if (key == "lights") { auto v = floats(row, 6, "light"); lights.push_back({v[0], v[1], v[2], v[3], v[4], v[5]}); }
        else { auto v = floats(row, 10, "sphere"); spheres.push_back({v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9]}); }
      }
    }
  }
  p.nspheres = (int)spheres.size(); p.nlights = (int)lights.size();
  if (p.w <= 0 || p.h <= 0) { fprintf(stderr, "megakernel: no image size in %s\n", argv[1]); return 1; }

  int dev = 0, optin = 0;
  CK(cudaSetDevice(dev));
  cudaDeviceProp prop;
  CK(cudaGetDeviceProperties(&prop, dev));
  CK(cudaDeviceGetAttribute(&optin, cudaDevAttrMaxSharedMemoryPerBlockOptin, dev));
  size_t shared_bytes = spheres.size() * sizeof(Sphere);
  p.use_shared = shared_bytes > 0 && shared_bytes <= (size_t)optin;
  if (p.use_shared) CK(cudaFuncSetAttribute(render, cudaFuncAttributeMaxDynamicSharedMemorySize, (int)shared_bytes));
  else shared_bytes = 0;

  Sphere* ds = nullptr; Light* dl = nullptr; float3* dout = nullptr;
  size_t pixels = (size_t)p.w * p.h;
  CK(cudaMalloc(&ds, spheres.size() * sizeof(Sphere) + 1));
  CK(cudaMalloc(&dl, lights.size() * sizeof(Light) + 1));
  CK(cudaMalloc(&dout, pixels * sizeof(float3)));
  if (!spheres.empty()) CK(cudaMemcpy(ds, spheres.data(), spheres.size() * sizeof(Sphere), cudaMemcpyHostToDevice));
  if (!lights.empty()) CK(cudaMemcpy(dl, lights.data(), lights.size() * sizeof(Light), cudaMemcpyHostToDevice));
  std::vector<float3> image(pixels);
  dim3 block(16, 16), grid((p.w + 15) / 16, (p.h + 15) / 16);
  cudaEvent_t start, stop;
  CK(cudaEventCreate(&start)); CK(cudaEventCreate(&stop));
  std::vector<float> device_ms, wall_ms;
  int total = warmup + (renders > 0 ? renders : 1);
  for (int i = 0; i < total; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    CK(cudaEventRecord(start));
    render<<<grid, block, shared_bytes>>>(p, ds, dl, dout);
    CK(cudaGetLastError());
    CK(cudaEventRecord(stop));
    CK(cudaMemcpy(image.data(), dout, pixels * sizeof(float3), cudaMemcpyDeviceToHost));
    auto t1 = std::chrono::steady_clock::now();
    float ms = 0.f;
    CK(cudaEventElapsedTime(&ms, start, stop));
    if (i >= warmup && renders > 0) {
      device_ms.push_back(ms);
      wall_ms.push_back(std::chrono::duration<float, std::milli>(t1 - t0).count());
    }
  }
  std::string tmp = std::string(argv[2]) + ".tmp";  // written whole, then renamed
  FILE* f = fopen(tmp.c_str(), "wb");
  if (!f) { fprintf(stderr, "megakernel: cannot write %s\n", argv[2]); return 1; }
  fprintf(f, "PF\n%d %d\n-1.0\n", p.w, p.h);
  for (int y = p.h - 1; y >= 0; --y) fwrite(&image[(size_t)y * p.w], sizeof(float3), p.w, f);
  if (fclose(f) != 0 || rename(tmp.c_str(), argv[2]) != 0) { fprintf(stderr, "megakernel: writing %s failed\n", argv[2]); return 1; }
  tmp = std::string(argv[3]) + ".tmp";
  f = fopen(tmp.c_str(), "w");
  if (!f) { fprintf(stderr, "megakernel: cannot write %s\n", argv[3]); return 1; }
  fprintf(f, "{\"device\": \"CUDA C++ megakernel on %s (%s memory spheres)\", \"device_ms\": [", prop.name, p.use_shared ? "shared" : "global");
  for (size_t i = 0; i < device_ms.size(); ++i) fprintf(f, "%s%.6f", i ? ", " : "", device_ms[i]);
  fprintf(f, "], \"wall_ms\": [");
  for (size_t i = 0; i < wall_ms.size(); ++i) fprintf(f, "%s%.6f", i ? ", " : "", wall_ms[i]);
  fprintf(f, "]}\n");
  if (fclose(f) != 0 || rename(tmp.c_str(), argv[3]) != 0) { fprintf(stderr, "megakernel: writing %s failed\n", argv[3]); return 1; }
  return 0;
}
