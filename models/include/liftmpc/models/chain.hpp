// Chain of masses (Wirsching, Bock, Diehl 2006; as in the acados C example), the
// project's benchmark spec section 2, written as the implicit ODE xdot - F(x, u) = 0.
//
// nm masses; the first is fixed at the origin, points 1..nm-1 move (NMF = nm - 1).
// x = [p_1, v_1, ..., p_NMF, v_NMF] (each in R^3), nx = 6 NMF, nz = 0, nu = 3.
// Spring force F_i = D (1 - L / |d_i|) d_i, d_1 = p_1, d_i = p_i - p_{i-1}.
// Passive points i < NMF: vdot_i = (F_{i+1} - F_i) / m - [0, 0, g]; the last point
// is controlled: vdot_NMF = u.
// parameters: nm (STRUCTURAL, integer 2..20), m, D, L, g (PHYSICAL).
#pragma once

#include <array>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "liftmpc/model.hpp"

namespace liftmpc {

struct Chain {
  enum Param { NM = 0, MASS, STIFFNESS, REST_LENGTH, GRAVITY, NP };
  static constexpr int kMinMasses = 2, kMaxMasses = 20;

  static ModelInfo make_info(const double* p = nullptr);
  explicit Chain(const double* p = nullptr);
  int nmf() const { return nmf_; }

  template <class T, class P>
  void residual(const T* xd, const T* x, const T* /*z*/, const T* u, const P* p, T* f) const {
    using std::sqrt;
    const P& m = p[MASS];
    const P& D = p[STIFFNESS];
    const P& L = p[REST_LENGTH];
    const P& g = p[GRAVITY];
    // Spring force of the link into point i (0-based), F_i.
    auto force = [&](int i, T* F) {
      T d[3];
      for (int j = 0; j < 3; ++j) d[j] = i == 0 ? x[j] : T(x[6 * i + j] - x[6 * (i - 1) + j]);
      const T n = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const T s = D * (1.0 - L / n);
      for (int j = 0; j < 3; ++j) F[j] = s * d[j];
    };
    T Fi[3], Fn[3];
    force(0, Fi);
    for (int i = 0; i < nmf_; ++i) {
      const int o = 6 * i;
      for (int j = 0; j < 3; ++j) f[o + j] = xd[o + j] - x[o + 3 + j];
      if (i + 1 < nmf_) {
        force(i + 1, Fn);
        for (int j = 0; j < 3; ++j) f[o + 3 + j] = xd[o + 3 + j] - (Fn[j] - Fi[j]) / m;
        f[o + 5] += g;
        for (int j = 0; j < 3; ++j) Fi[j] = Fn[j];
      } else {
        for (int j = 0; j < 3; ++j) f[o + 3 + j] = xd[o + 3 + j] - u[j];
      }
    }
  }

  /// Forward directional derivatives, hand-written (the tangent of residual(); the
  /// interface of DeltaRobot::residual_tangent): link i's force F = s d with
  /// s = D (1 - L / |d|) has dF = s dd + (D L / |d|^3) (d . dd) d.
  template <class V>
  void residual_tangent(const double* xd, const double* x, const double* z, const double* u,
                        const double* p, int nchunk, const V* seeds, int ld, double* f, V* df,
                        int ldf) const {
    residual(xd, x, z, u, p, f);
    const double D = p[STIFFNESS], L = p[REST_LENGTH], inv_m = 1.0 / p[MASS];
    const int nx = 6 * nmf_;
    double d[kMaxMasses][3], s[kMaxMasses], c[kMaxMasses];
    for (int i = 0; i < nmf_; ++i) {
      for (int j = 0; j < 3; ++j) d[i][j] = i == 0 ? x[j] : x[6 * i + j] - x[6 * (i - 1) + j];
      const double n = std::sqrt(d[i][0] * d[i][0] + d[i][1] * d[i][1] + d[i][2] * d[i][2]);
      s[i] = D * (1.0 - L / n);
      c[i] = D * L / (n * n * n);
    }
    for (int ch = 0; ch < nchunk; ++ch) {
      const V* Dxd = seeds + static_cast<std::ptrdiff_t>(ch) * ld;
      const V* Dx = Dxd + nx;
      const V* Du = Dx + nx;  // nz = 0
      V* Df = df + static_cast<std::ptrdiff_t>(ch) * ldf;
      auto dforce = [&](int i, V* dF) {
        V dd[3];
        for (int j = 0; j < 3; ++j) dd[j] = i == 0 ? Dx[j] : Dx[6 * i + j] - Dx[6 * (i - 1) + j];
        const V dot = d[i][0] * dd[0] + d[i][1] * dd[1] + d[i][2] * dd[2];
        for (int j = 0; j < 3; ++j) dF[j] = s[i] * dd[j] + (c[i] * d[i][j]) * dot;
      };
      V dFi[3], dFn[3];
      dforce(0, dFi);
      for (int i = 0; i < nmf_; ++i) {
        const int o = 6 * i;
        for (int j = 0; j < 3; ++j) Df[o + j] = Dxd[o + j] - Dx[o + 3 + j];
        if (i + 1 < nmf_) {
          dforce(i + 1, dFn);
          for (int j = 0; j < 3; ++j) Df[o + 3 + j] = Dxd[o + 3 + j] - (dFn[j] - dFi[j]) * inv_m;
          for (int j = 0; j < 3; ++j) dFi[j] = dFn[j];
        } else {
          for (int j = 0; j < 3; ++j) Df[o + 3 + j] = Dxd[o + 3 + j] - Du[j];
        }
      }
    }
  }

 private:
  int nmf_ = 3;
};

/// Rest position of the chain with its last point at `end_point`: all velocities 0,
/// the spring forces of every passive point balanced against gravity (u = 0 keeps it).
/// Found by damped Newton's method on the static equilibrium, starting from the
/// straight line. params: the chain's parameter vector (5 values; params[0] must equal
/// nm) or empty for the defaults. x gets 6 (nm - 1) values. Returns false with *error
/// if the input is invalid or Newton does not converge.
bool chain_rest_position(int nm, const std::array<double, 3>& end_point,
                         std::span<const double> params, std::vector<double>& x,
                         std::string* error = nullptr);

}  // namespace liftmpc
