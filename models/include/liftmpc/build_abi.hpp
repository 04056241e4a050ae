// The Eigen ABI and instruction set a translation unit was compiled for.
//
// Eigen's alignment (EIGEN_MAX_ALIGN_BYTES / EIGEN_MAX_STATIC_ALIGN_BYTES) follows
// the instruction set: 16 bytes for SSE2, 32 for AVX, 64 for AVX-512. Code built
// for different values must not share Eigen objects or Eigen's out-of-line
// template code within one binary (docs/fit.md, "One solver build"). Each
// library reports what its own translation units saw, so a test can check that
// every binary (service, liftmpc-fit, benchmarks, tests) runs the one build:
//
//   models_build_abi()   liftmpc_models  (models/src/build_abi.cpp)
//   solver_build_abi()   liftmpc_solver  (solver/src/rti/build_abi.cpp)
//   LIFTMPC_THIS_BUILD_ABI()  the including translation unit itself
//
// Header-only on purpose: the macro expands in the caller's translation unit.
// (Not included by liftmpc/model.hpp: it pulls in Eigen/Core.)
#pragma once

#include <Eigen/Core>
#include <string>

namespace liftmpc {

struct BuildAbi {
  int eigen_max_align_bytes = 0;         ///< EIGEN_MAX_ALIGN_BYTES
  int eigen_max_static_align_bytes = 0;  ///< EIGEN_MAX_STATIC_ALIGN_BYTES
  std::string isa;                       ///< widest x86 SIMD extension enabled, e.g. "avx512f+fma"
  bool operator==(const BuildAbi&) const = default;
};

/// "eigen_max_align_bytes=64 eigen_max_static_align_bytes=64 isa=avx512f+fma"
inline std::string to_string(const BuildAbi& a) {
  return "eigen_max_align_bytes=" + std::to_string(a.eigen_max_align_bytes) +
         " eigen_max_static_align_bytes=" + std::to_string(a.eigen_max_static_align_bytes) +
         " isa=" + a.isa;
}

/// What liftmpc_models' / liftmpc_solver's translation units were compiled with.
BuildAbi models_build_abi();
BuildAbi solver_build_abi();

}  // namespace liftmpc

#if defined(__AVX512F__)
#define LIFTMPC_BUILD_ISA_SIMD "avx512f"
#elif defined(__AVX2__)
#define LIFTMPC_BUILD_ISA_SIMD "avx2"
#elif defined(__AVX__)
#define LIFTMPC_BUILD_ISA_SIMD "avx"
#elif defined(__SSE4_2__)
#define LIFTMPC_BUILD_ISA_SIMD "sse4.2"
#elif defined(__SSE2__)
#define LIFTMPC_BUILD_ISA_SIMD "sse2"
#else
#define LIFTMPC_BUILD_ISA_SIMD "generic"
#endif
#if defined(__FMA__)
#define LIFTMPC_BUILD_ISA LIFTMPC_BUILD_ISA_SIMD "+fma"
#else
#define LIFTMPC_BUILD_ISA LIFTMPC_BUILD_ISA_SIMD
#endif

/// The BuildAbi of the translation unit in which this macro expands.
#define LIFTMPC_THIS_BUILD_ABI() \
  (::liftmpc::BuildAbi{EIGEN_MAX_ALIGN_BYTES, EIGEN_MAX_STATIC_ALIGN_BYTES, LIFTMPC_BUILD_ISA})
