#pragma once
// Several pixels at a time: GCC/Clang vector types, one SSE register (4 lanes) or, in a file compiled for AVX,
// one AVX register (8 lanes). The renderer's kernel is written on these so that every arithmetic step is one
// vector instruction; only the texel fetches and the per-face table reads go lane by lane. The kernel is
// compiled once per instruction set (render_kernel_*.cpp), each copy in its own namespace
// SLAMLENS_SIM_KERNEL, so the copies' lane types never meet. Only IEEE add, multiply, divide and compare are
// used (no fused multiply-add), so every copy computes the same bits.
#include <cstdint>
#include <cstring>

#ifndef SLAMLENS_SIM_KERNEL
#error "lanes.hpp is included by a render_kernel_*.cpp file that names its kernel (SLAMLENS_SIM_KERNEL)"
#endif

namespace slamlens::sim::SLAMLENS_SIM_KERNEL {

#if defined(__AVX__)
inline constexpr int kLanes = 8;
#else
inline constexpr int kLanes = 4;
#endif
using FloatLanes = float __attribute__((vector_size(4 * kLanes)));
using IntLanes = std::int32_t __attribute__((vector_size(4 * kLanes)));  // comparisons give -1 (true) or 0

inline FloatLanes load_lanes(const float* p) {
  FloatLanes v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline IntLanes load_lanes(const std::int32_t* p) {
  IntLanes v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store_lanes(float* p, FloatLanes v) { std::memcpy(p, &v, sizeof v); }
inline void store_lanes(std::int32_t* p, IntLanes v) { std::memcpy(p, &v, sizeof v); }

inline FloatLanes splat(float x) { return FloatLanes{} + x; }
inline IntLanes splat(std::int32_t x) { return IntLanes{} + x; }

inline IntLanes to_int(FloatLanes x) { return __builtin_convertvector(x, IntLanes); }  // truncates
inline FloatLanes to_float(IntLanes x) { return __builtin_convertvector(x, FloatLanes); }

// std::floor for |x| < 2^31.
inline FloatLanes floor_lanes(FloatLanes x) {
  const FloatLanes truncated = to_float(to_int(x));
  return truncated > x ? truncated - 1.0f : truncated;
}
inline FloatLanes abs_lanes(FloatLanes x) { return x < 0.0f ? -x : x; }
inline FloatLanes min_lanes(FloatLanes a, FloatLanes b) { return b < a ? b : a; }
inline FloatLanes max_lanes(FloatLanes a, FloatLanes b) { return b > a ? b : a; }
// Whether any lane of a comparison result is true (the lanes' bits or-ed as 64-bit words).
inline bool any_lane(IntLanes mask) {
  std::uint64_t words[kLanes / 2];
  std::memcpy(words, &mask, sizeof words);
  std::uint64_t any = 0;
  for (const std::uint64_t w : words) any |= w;
  return any != 0;
}
inline bool all_equal(IntLanes v) { return !any_lane(v != splat(v[0])); }

// log2 of positive normal floats within about 1e-7 (the mantissa's natural log by the Cephes logf polynomial on
// [sqrt(1/2), sqrt(2)), plus the exponent): the level of detail of a pixel footprint, without a libm call per lane.
inline FloatLanes log2_lanes(FloatLanes x) {
  IntLanes bits;
  std::memcpy(&bits, &x, sizeof bits);
  IntLanes exponent = ((bits >> 23) & 0xff) - 127;
  const IntLanes mantissa_bits = (bits & 0x007fffff) | 0x3f800000;  // the mantissa as a float in [1, 2)
  FloatLanes m;
  std::memcpy(&m, &mantissa_bits, sizeof m);
  const IntLanes high = m > splat(1.41421356f);
  m = high ? m * 0.5f : m;
  exponent -= high;  // high is -1 where true
  const FloatLanes y = m - 1.0f, y2 = y * y;
  FloatLanes p = splat(7.0376836292e-2f);
  p = p * y - 1.1514610310e-1f;
  p = p * y + 1.1676998740e-1f;
  p = p * y - 1.2420140846e-1f;
  p = p * y + 1.4249322787e-1f;
  p = p * y - 1.6668057665e-1f;
  p = p * y + 2.0000714765e-1f;
  p = p * y - 2.4999993993e-1f;
  p = p * y + 3.3333331174e-1f;
  const FloatLanes ln_m = y + (y2 * y * p - 0.5f * y2);
  return to_float(exponent) + ln_m * 1.44269504089f;
}

}  // namespace slamlens::sim::SLAMLENS_SIM_KERNEL
