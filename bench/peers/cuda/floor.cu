// The GPU's FP32 rate and memory bandwidth, measured, for `strata bench --floor`.
//
//   nvcc -O3 -arch=sm_90 -o floor floor.cu && ./floor > floor.json
//
// FP32: every thread runs 8 independent chains of fused multiply-adds (2 flops each), so
// the pipes stay full; the best of 5 launches. Bandwidth: a float4 copy of 1 GiB (read +
// written bytes over time), the best of 5. Prints one JSON object.
#include <cuda_runtime.h>
#include <cstdio>
#include <cstdlib>

#define CK(x)                                                              \
  do {                                                                     \
    cudaError_t e_ = (x);                                                  \
    if (e_ != cudaSuccess) {                                               \
      fprintf(stderr, "floor: %s: %s\n", #x, cudaGetErrorString(e_));      \
      exit(1);                                                             \
    }                                                                      \
  } while (0)

constexpr int ITERS = 4096;

__global__ void fma_chains(float* out, float a, float b) {
  float x[8];
#pragma unroll
  for (int k = 0; k < 8; ++k) x[k] = threadIdx.x * 1e-3f + k;
  for (int i = 0; i < ITERS; ++i) {
#pragma unroll
    for (int k = 0; k < 8; ++k) x[k] = fmaf(x[k], a, b);
  }
  float s = 0.f;
#pragma unroll
  for (int k = 0; k < 8; ++k) s += x[k];
  // Written only when impossible, so the work stays and nothing is stored.
  if (s == 1.2345e-30f) out[blockIdx.x] = s;
}

__global__ void copy(const float4* __restrict__ in, float4* __restrict__ out, size_t n) {
  for (size_t i = blockIdx.x * (size_t)blockDim.x + threadIdx.x; i < n; i += (size_t)gridDim.x * blockDim.x)
    out[i] = in[i];
}

template <typename F>
static float best_ms(F launch) {
  cudaEvent_t a, b;
  CK(cudaEventCreate(&a)); CK(cudaEventCreate(&b));
  launch();  // warm-up
  CK(cudaDeviceSynchronize());
  float best = 1e30f;
  for (int r = 0; r < 5; ++r) {
    CK(cudaEventRecord(a));
    launch();
    CK(cudaEventRecord(b));
    CK(cudaEventSynchronize(b));
    float ms; CK(cudaEventElapsedTime(&ms, a, b));
    if (ms < best) best = ms;
  }
  return best;
}

int main() {
  cudaDeviceProp prop;
  CK(cudaGetDeviceProperties(&prop, 0));
  float* sink; CK(cudaMalloc(&sink, 1 << 20));
  int blocks = prop.multiProcessorCount * 32, threads = 256;
  float fma_ms = best_ms([&] { fma_chains<<<blocks, threads>>>(sink, 0.999f, 1e-3f); CK(cudaGetLastError()); });
  double flops = 2.0 * 8 * ITERS * (double)blocks * threads;
  size_t bytes = (size_t)1 << 30, n = bytes / sizeof(float4);
  float4 *in, *out;
  CK(cudaMalloc(&in, bytes)); CK(cudaMalloc(&out, bytes));
  CK(cudaMemset(in, 0, bytes));
  float copy_ms = best_ms([&] { copy<<<prop.multiProcessorCount * 8, 512>>>(in, out, n); CK(cudaGetLastError()); });
  int driver = 0; CK(cudaDriverGetVersion(&driver));
  printf("{\"device\": \"%s\", \"driver\": \"CUDA %d.%d\", \"fp32_gflops\": %.1f, \"bandwidth_gbs\": %.1f}\n",
         prop.name, driver / 1000, (driver % 1000) / 10, flops / (fma_ms * 1e-3) / 1e9,
         2.0 * bytes / (copy_ms * 1e-3) / 1e9);
  return 0;
}
