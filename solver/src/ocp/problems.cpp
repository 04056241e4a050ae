// The benchmark problems of docs/ocp.md as OCP definitions.
//
// Sources of the numbers:
// - Delta robot: seed paper Section 6.1 (Quirynen, Gros, Diehl 2015), made exact in the
//   project's model notes: default parameters l = 0.6 m, l_arm = 0.2 m, m = 0.05 kg,
//   J = 0.1 kg m^2, g = 9.81 m/s^2; equilibrium at theta = 0: p = (0, 0, -sqrt(l^2 - l_arm^2)),
//   T_eq = m g l_arm / 3. The paper states no horizon, weights or bounds; the project's
//   benchmark definition chooses N = 20, Ts = 0.02 s, the diagonal weights below,
//   |T| <= 0.5 N m and |u| <= 20 N m/s.
// - Chain of masses: Wirsching, Bock, Diehl (2006), "Fast NMPC of a chain of masses
//   connected by springs", as set up in the acados C example (chain_model / ex_ocp_chain):
//   m = 0.03, D = 1.0, L = 0.033, g = 9.81, N = 15, Ts = 0.25 s, |u_j| <= 10,
//   wall y >= -0.01, and the rest positions x0 / xref and the converged optimal costs
//   (Gauss S = 3, N_s = 1, from x = xref, u = 0) copied from that example's data.
#include "liftmpc/problems.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace liftmpc::problems {
namespace {

// Delta robot default parameters (model notes, "Symbols and default parameters").
constexpr double kL = 0.6, kLArm = 0.2, kMass = 0.05, kInertia = 0.1, kGravity = 9.81;
constexpr double kTeq = kMass * kGravity * kLArm / 3.0;  // 0.0327 N m

// Chain of masses physical parameters (Wirsching et al. 2006 / acados chain example).
constexpr double kChainMass = 0.03, kChainD = 1.0, kChainL = 0.033, kChainG = 9.81;

constexpr double kInf = std::numeric_limits<double>::infinity();

Bounds symmetric_bounds(std::initializer_list<int32_t> idx, double b) {
  Bounds out;
  for (int32_t i : idx) {
    out.idx.push_back(i);
    out.lower.push_back(-b);
    out.upper.push_back(b);
  }
  return out;
}

void check_nm(int nm) {
  if (nm < 3 || nm > 5)
    throw std::invalid_argument("problems::chain: nm must be 3, 4 or 5 (published data), got " + std::to_string(nm));
}

}  // namespace

OcpDefinition delta_robot(IntegratorScheme scheme, int stages, int steps, const std::array<double, 3>& p_ref) {
  OcpDefinition d;
  d.id = "delta_robot";
  d.model = "delta_robot";
  // [l, l_arm, m, J, g, p_ref_x, p_ref_y, p_ref_z]
  d.model_parameters = {kL, kLArm, kMass, kInertia, kGravity, p_ref[0], p_ref[1], p_ref[2]};
  d.N = 20;
  d.Ts = 0.02;
  d.integrator.scheme = scheme;
  d.integrator.stages = stages;
  d.integrator.steps = steps;
  d.integrator.newton_iterations = 5;

  // x = [theta(3), p(3), thetadot(3), pdot(3), T(3), I(3)], nx = 18, nu = 3.
  // Stage residual y = [p; v(6); T; I; u] (18 rows) selects x[3..17] and u.
  constexpr int nx = 18, nu = 3, ny = 18, ny_N = 9;
  auto& c = d.cost;
  c.Vx = Matrix(ny, nx);
  c.Vu = Matrix(ny, nu);
  for (int r = 0; r < 15; ++r) c.Vx(r, 3 + r) = 1.0;
  for (int r = 0; r < 3; ++r) c.Vu(15 + r, r) = 1.0;
  std::vector<double> w;
  for (int i = 0; i < 3; ++i) w.push_back(1e4);   // p - p_ref
  for (int i = 0; i < 6; ++i) w.push_back(1e-1);  // v = (thetadot, pdot)
  for (int i = 0; i < 3; ++i) w.push_back(1.0);   // T - T_eq
  for (int i = 0; i < 3; ++i) w.push_back(1e2);   // I
  for (int i = 0; i < 3; ++i) w.push_back(1e-3);  // u
  c.W = Matrix::diagonal(w);
  c.yref.assign(ny, 0.0);
  for (int i = 0; i < 3; ++i) c.yref[i] = p_ref[i];
  for (int i = 0; i < 3; ++i) c.yref[9 + i] = kTeq;

  c.Vx_N = Matrix(ny_N, nx);
  for (int r = 0; r < ny_N; ++r) c.Vx_N(r, 3 + r) = 1.0;
  c.W_N = Matrix::diagonal({1e4, 1e4, 1e4, 1e-1, 1e-1, 1e-1, 1e-1, 1e-1, 1e-1});
  c.yref_N.assign(ny_N, 0.0);
  for (int i = 0; i < 3; ++i) c.yref_N[i] = p_ref[i];

  // |T| <= 0.5 N m on stages 1..N-1 and N; |u| <= 20 N m/s.
  d.constraints.x = symmetric_bounds({12, 13, 14}, 0.5);
  d.constraints.x_N = symmetric_bounds({12, 13, 14}, 0.5);
  d.constraints.u = symmetric_bounds({0, 1, 2}, 20.0);

  d.x_init = delta_robot_equilibrium_state();
  d.u_init.assign(nu, 0.0);
  return d;
}

std::vector<double> delta_robot_equilibrium_state() {
  std::vector<double> x(18, 0.0);
  x[5] = -std::sqrt(kL * kL - kLArm * kLArm);  // p_z = -0.565685424949238
  for (int i = 0; i < 3; ++i) x[12 + i] = kTeq;
  return x;
}

std::vector<std::array<double, 3>> delta_robot_targets() {
  // The benchmark's closed-loop sequence, 1 s (50 samples of 0.02 s) each.
  return {{0.05, 0.05, -0.55}, {-0.05, 0.03, -0.60}, {0.0, -0.05, -0.52}, {0.0, 0.0, -0.565685}};
}

std::vector<double> chain_x0(int nm) {
  check_nm(nm);
  switch (nm) {
    case 3:
      return {0, 0.7515916, 0.1278759, 0, 0, 0, 0, 1.499204, 0.5610612, 0, 0, 0};
    case 4:
      return {0, 0.5032041, -0.07769721, 0, 0, 0, 0, 1.003649, 0.1580021, 0, 0, 0,
              0, 1.496478, 0.6983220,   0, 0, 0};
    default:
      return {0, 0.3764082, -0.2416661, 0, 0, 0, 0, 0.7573931, -0.1646661, 0, 0, 0,
              0, 1.128833,  0.2239524,  0, 0, 0, 0, 1.492903,  0.9121851,  0, 0, 0};
  }
}

std::vector<double> chain_xref(int nm) {
  check_nm(nm);
  switch (nm) {
    case 3:
      return {0.5004512, 0, -0.1255946, 0, 0, 0, 0.9997706, 0, 0.06279253, 0, 0, 0};
    case 4:
      return {0.3322328, 0, -0.2503833, 0, 0, 0, 0.6704168, 0, -0.1798694, 0, 0, 0,
              0.9977296, 0, 0.2033002,  0, 0, 0};
    default:
      return {0.2454736, 0, -0.3694192, 0, 0, 0, 0.5049815, 0, -0.4238242, 0, 0, 0,
              0.7545492, 0, -0.1528860, 0, 0, 0, 0.9945382, 0, 0.4185054,  0, 0, 0};
  }
}

double chain_reference_cost(int nm) {
  check_nm(nm);
  switch (nm) {
    case 3: return 0.31315797225;
    case 4: return 0.38152128571;
    default: return 0.45074484626;
  }
}

OcpDefinition chain(int nm, IntegratorScheme scheme, int stages, int steps) {
  check_nm(nm);
  const int nmf = nm - 1, nx = 6 * nmf, nu = 3, ny = nx + nu;
  OcpDefinition d;
  d.id = "chain" + std::to_string(nm);
  d.model = "chain";
  d.model_parameters = {static_cast<double>(nm), kChainMass, kChainD, kChainL, kChainG};
  d.N = 15;
  d.Ts = 0.25;
  d.integrator.scheme = scheme;
  d.integrator.stages = stages;
  d.integrator.steps = steps;
  d.integrator.newton_iterations = 5;

  const std::vector<double> xref = chain_xref(nm);
  // 0.5 (1e-2 |x - xref|^2 + |u|^2): y = [x; u], W = diag(1e-2 (nx), 1 (nu)).
  auto& c = d.cost;
  c.Vx = Matrix(ny, nx);
  c.Vu = Matrix(ny, nu);
  for (int i = 0; i < nx; ++i) c.Vx(i, i) = 1.0;
  for (int i = 0; i < nu; ++i) c.Vu(nx + i, i) = 1.0;
  std::vector<double> w(ny, 1e-2);
  for (int i = 0; i < nu; ++i) w[nx + i] = 1.0;
  c.W = Matrix::diagonal(w);
  c.yref = xref;
  c.yref.resize(ny, 0.0);
  // Terminal 0.5 * 1e-2 |x_N - xref|^2.
  c.Vx_N = Matrix::identity(nx);
  c.W_N = Matrix::diagonal(std::vector<double>(nx, 1e-2));
  c.yref_N = xref;

  d.constraints.u = symmetric_bounds({0, 1, 2}, 10.0);
  // Wall: the y coordinate of every moving point >= -0.01 (x = [p_1, v_1, p_2, v_2, ...]).
  for (int i = 0; i < nmf; ++i) {
    d.constraints.x.idx.push_back(6 * i + 1);
    d.constraints.x.lower.push_back(-0.01);
    d.constraints.x.upper.push_back(kInf);
  }
  d.x_init = xref;
  d.u_init.assign(nu, 0.0);
  return d;
}

}  // namespace liftmpc::problems
