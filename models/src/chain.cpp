#include "liftmpc/models/chain.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace liftmpc {

namespace {
// Defaults: benchmark spec section 2 (m = 0.03, D = 1.0, L = 0.033, g = 9.81), nm = 4.
constexpr double kDefaults[Chain::NP] = {4.0, 0.03, 1.0, 0.033, 9.81};

int masses_of(const double* p) {
  if (!p || !std::isfinite(p[Chain::NM])) return static_cast<int>(kDefaults[Chain::NM]);
  return std::clamp(static_cast<int>(std::lround(p[Chain::NM])), Chain::kMinMasses,
                    Chain::kMaxMasses);
}
}  // namespace

Chain::Chain(const double* p) : nmf_(masses_of(p) - 1) {}

ModelInfo Chain::make_info(const double* p) {
  const int nm = masses_of(p), nmf = nm - 1;
  ModelInfo info;
  info.name = "chain";
  info.nx = 6 * nmf;
  info.nz = 0;
  info.nu = 3;
  info.parameters = {
      {"nm", kDefaults[NM], ParameterKind::STRUCTURAL,
       "number of masses (the first is fixed at the origin); integer", double(kMinMasses),
       double(kMaxMasses)},
      {"m", kDefaults[MASS], ParameterKind::PHYSICAL, "mass of each point [kg]", 1e-8, 1e3},
      {"D", kDefaults[STIFFNESS], ParameterKind::PHYSICAL, "spring stiffness [N/m]", 1e-8, 1e6},
      {"L", kDefaults[REST_LENGTH], ParameterKind::PHYSICAL, "spring rest length [m]", 0.0, 1e2},
      {"g", kDefaults[GRAVITY], ParameterKind::PHYSICAL, "gravity [m/s^2]", 0.0, 100.0},
  };
  const char* comp[6] = {"px", "py", "pz", "vx", "vy", "vz"};
  for (int i = 1; i <= nmf; ++i)
    for (int j = 0; j < 6; ++j) info.state_names.push_back(std::string(comp[j]) + std::to_string(i));
  info.control_names = {"ux", "uy", "uz"};
  return info;
}

bool chain_rest_position(int nm, const std::array<double, 3>& end_point,
                         std::span<const double> params, std::vector<double>& x,
                         std::string* error) {
  auto fail = [&](const std::string& msg) {
    if (error) *error = msg;
    return false;
  };
  if (nm < Chain::kMinMasses || nm > Chain::kMaxMasses)
    return fail("nm: must be an integer in [2, 20], got " + std::to_string(nm));
  const double* prm = kDefaults;
  if (!params.empty()) {
    if (params.size() != Chain::NP)
      return fail("params: expected 5 chain parameters (nm, m, D, L, g), got " +
                  std::to_string(params.size()));
    if (params[Chain::NM] != nm)
      return fail("params[0] (nm): " + std::to_string(params[0]) + " differs from nm = " +
                  std::to_string(nm));
    prm = params.data();
  }
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(end_point[i])) return fail("end_point: must be finite");
  const int nmf = nm - 1;
  const double m = prm[Chain::MASS], D = prm[Chain::STIFFNESS], L = prm[Chain::REST_LENGTH],
               g = prm[Chain::GRAVITY];
  const Eigen::Vector3d pe(end_point[0], end_point[1], end_point[2]);
  if (pe.norm() == 0.0) return fail("end_point: must differ from the fixed point (origin)");
  // Unknowns: the free points 1..nmf-1 (the last one is fixed at end_point).
  const int nf = nmf - 1, n = 3 * nf;
  Eigen::VectorXd q(n);
  for (int i = 0; i < nf; ++i) q.segment<3>(3 * i) = pe * (double(i + 1) / nmf);
  auto point = [&](const Eigen::VectorXd& qq, int i) -> Eigen::Vector3d {  // i = 0: origin
    if (i == 0) return Eigen::Vector3d::Zero();
    if (i == nmf) return pe;
    return qq.segment<3>(3 * (i - 1));
  };
  // Residual: for free point i (1..nf): F_{i+1} - F_i - m g e_z, and its Jacobian.
  auto eval = [&](const Eigen::VectorXd& qq, Eigen::VectorXd& r, Eigen::MatrixXd* Jm) {
    r.setZero(n);
    if (Jm) Jm->setZero(n, n);
    for (int link = 1; link <= nmf; ++link) {  // link from point link-1 to point link
      const Eigen::Vector3d d = point(qq, link) - point(qq, link - 1);
      const double dn = d.norm();
      const Eigen::Vector3d F = D * (1.0 - L / dn) * d;
      const Eigen::Matrix3d dF =
          D * ((1.0 - L / dn) * Eigen::Matrix3d::Identity() + (L / (dn * dn * dn)) * d * d.transpose());
      // The link force F_link acts on point link-1 with +, on point link with -.
      const int a = link - 1, b = link;  // point indices
      if (a >= 1) r.segment<3>(3 * (a - 1)) += F;
      if (b <= nf) r.segment<3>(3 * (b - 1)) -= F;
      if (Jm) {
        // dF/d(point b) = dF, dF/d(point a) = -dF
        auto add = [&](int row_pt, double sign_row) {
          if (row_pt < 1 || row_pt > nf) return;
          if (b <= nf) Jm->block<3, 3>(3 * (row_pt - 1), 3 * (b - 1)) += sign_row * dF;
          if (a >= 1) Jm->block<3, 3>(3 * (row_pt - 1), 3 * (a - 1)) -= sign_row * dF;
        };
        add(a, 1.0);
        add(b, -1.0);
      }
    }
    for (int i = 0; i < nf; ++i) r[3 * i + 2] -= m * g;
  };
  Eigen::VectorXd r, rt;
  Eigen::MatrixXd Jm;
  bool converged = n == 0;
  for (int it = 0; it < 100 && !converged; ++it) {
    eval(q, r, &Jm);
    const double r0 = r.norm();
    if (r0 < 1e-13 * std::max(1.0, m * g)) {
      converged = true;
      break;
    }
    const Eigen::VectorXd dq = Jm.fullPivLu().solve(-r);
    if (!dq.allFinite()) return fail("chain_rest_position: singular Newton matrix");
    double t = 1.0;
    for (int ls = 0; ls < 30; ++ls, t *= 0.5) {
      eval(q + t * dq, rt, nullptr);
      if (rt.allFinite() && rt.norm() < (1.0 - 1e-4 * t) * r0) break;
    }
    q += t * dq;
    if (t * dq.norm() < 1e-15 * std::max(1.0, q.norm())) {
      eval(q, r, nullptr);
      converged = r.norm() < 1e-10 * std::max(1.0, m * g);
      break;
    }
  }
  if (!converged) return fail("chain_rest_position: Newton did not converge");
  x.assign(6 * nmf, 0.0);
  for (int i = 1; i <= nmf; ++i) {
    const Eigen::Vector3d pi = point(q, i);
    for (int j = 0; j < 3; ++j) x[6 * (i - 1) + j] = pi[j];
  }
  return true;
}

}  // namespace liftmpc
