// Validation of OCP definitions and state estimates (see docs/ocp.md for the rules).
//
// Every check is done on sizes first and on values second; nothing is
// allocated from a size taken from the definition before that size has been
// checked against the model's dimensions or the limits of OcpLimits, so no
// input can make the validator run out of memory or index out of range.
// Thread safety: all functions are pure (no shared state); call concurrently.
#include "liftmpc/ocp_validate.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "liftmpc/expression/expression_model.hpp"
#include "liftmpc/registry.hpp"

namespace liftmpc {
namespace {

/// At most this many value errors (NaN, Inf, bound order...) per field; the rest is summarized.
constexpr int kMaxErrorsPerField = 5;

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, r.ptr);
}

std::string shape(int64_t r, int64_t c) { return std::to_string(r) + "x" + std::to_string(c); }

struct Errors {
  std::vector<ValidationError>& out;
  void add(std::string field, std::string reason) { out.push_back({std::move(field), std::move(reason)}); }
};

/// Counts value errors of one field and summarizes those beyond kMaxErrorsPerField.
class FieldCounter {
 public:
  FieldCounter(Errors& e, std::string field) : e_(e), field_(std::move(field)) {}
  ~FieldCounter() {
    if (n_ > kMaxErrorsPerField)
      e_.add(field_, std::to_string(n_ - kMaxErrorsPerField) + " more invalid values not listed");
  }
  void add(std::string field, std::string reason) {
    if (++n_ <= kMaxErrorsPerField) e_.add(std::move(field), std::move(reason));
  }

 private:
  Errors& e_;
  std::string field_;
  int64_t n_ = 0;
};

void check_finite_vector(Errors& e, const std::string& field, const std::vector<double>& v) {
  FieldCounter fc(e, field);
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) fc.add(field + "[" + std::to_string(i) + "]", "not finite (" + num(v[i]) + ")");
}

/// Size in {0, n} or (when per_stage > 0) n * per_stage.
void check_vector_size(Errors& e, const std::string& field, const std::vector<double>& v, int64_t n,
                       int64_t stages, const char* what_n, const char* what_stages) {
  const auto s = static_cast<int64_t>(v.size());
  if (s == 0 || s == n || (stages > 0 && s == n * stages)) return;
  std::string reason = "expected 0 or " + std::to_string(n) + " (" + what_n + ")";
  if (stages > 0) reason += " or " + std::to_string(n * stages) + " (" + what_stages + ")";
  reason += " values, got " + std::to_string(s);
  e.add(field, reason);
}

/// Shape and data of a matrix; true when it is well-formed (rows*cols == data.size()).
bool check_matrix_form(Errors& e, const std::string& field, const Matrix& m) {
  if (m.rows < 0 || m.cols < 0) {
    e.add(field, "negative dimensions " + shape(m.rows, m.cols));
    return false;
  }
  const int64_t expect = static_cast<int64_t>(m.rows) * m.cols;
  if (static_cast<int64_t>(m.data.size()) != expect) {
    e.add(field, "data has " + std::to_string(m.data.size()) + " values, expected rows*cols = " +
                     std::to_string(expect) + " (" + shape(m.rows, m.cols) + ")");
    return false;
  }
  return true;
}

bool check_matrix_finite(Errors& e, const std::string& field, const Matrix& m) {
  FieldCounter fc(e, field);
  bool ok = true;
  for (int32_t r = 0; r < m.rows; ++r)
    for (int32_t c = 0; c < m.cols; ++c) {
      const double v = m(r, c);
      if (!std::isfinite(v)) {
        ok = false;
        fc.add(field + "[" + std::to_string(r) + "," + std::to_string(c) + "]", "not finite (" + num(v) + ")");
      }
    }
  return ok;
}

/// W: ny x ny, finite, symmetric (relative 1e-12), positive semidefinite.
void check_weight(Errors& e, const std::string& field, const Matrix& W, int ny, const std::string& ny_text) {
  if (!check_matrix_form(e, field, W)) return;
  if (W.rows != ny || W.cols != ny) {
    e.add(field, "expected " + shape(ny, ny) + " (" + ny_text + "), got " + shape(W.rows, W.cols));
    return;
  }
  if (ny == 0) return;
  if (!check_matrix_finite(e, field, W)) return;
  double scale = 0.0;
  for (double v : W.data) scale = std::max(scale, std::abs(v));
  const double sym_tol = 1e-12 * scale;
  for (int r = 0; r < ny; ++r)
    for (int c = r + 1; c < ny; ++c)
      if (std::abs(W(r, c) - W(c, r)) > sym_tol) {
        e.add(field, "not symmetric: [" + std::to_string(r) + "," + std::to_string(c) + "] = " + num(W(r, c)) +
                         " but [" + std::to_string(c) + "," + std::to_string(r) + "] = " + num(W(c, r)));
        return;
      }
  // Positive semidefinite: smallest eigenvalue of the symmetric part >= -1e-10 * |W|_max.
  Eigen::MatrixXd A(ny, ny);
  for (int r = 0; r < ny; ++r)
    for (int c = 0; c < ny; ++c) A(r, c) = 0.5 * (W(r, c) + W(c, r));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success) {
    e.add(field, "eigenvalue computation failed (cannot prove positive semidefinite)");
    return;
  }
  const double lmin = es.eigenvalues().minCoeff();
  if (lmin < -1e-10 * scale)
    e.add(field, "not positive semidefinite (smallest eigenvalue " + num(lmin) + ")");
}

void check_bounds(Errors& e, const std::string& field, const Bounds& b, int n, const std::string& n_text) {
  const std::size_t ni = b.idx.size();
  bool sizes_ok = true;
  if (b.lower.size() != ni) {
    e.add(field + ".lower", "expected " + std::to_string(ni) + " values (size of idx), got " +
                                std::to_string(b.lower.size()));
    sizes_ok = false;
  }
  if (b.upper.size() != ni) {
    e.add(field + ".upper", "expected " + std::to_string(ni) + " values (size of idx), got " +
                                std::to_string(b.upper.size()));
    sizes_ok = false;
  }
  {
    FieldCounter fc(e, field + ".idx");
    std::vector<int64_t> first(static_cast<std::size_t>(std::max(n, 0)), -1);  // n is a model dimension
    for (std::size_t j = 0; j < ni; ++j) {
      const int32_t i = b.idx[j];
      const std::string f = field + ".idx[" + std::to_string(j) + "]";
      if (i < 0 || i >= n) {
        fc.add(f, "out of range: " + std::to_string(i) + " not in 0.." + std::to_string(n - 1) + " (" + n_text + ")");
      } else if (first[static_cast<std::size_t>(i)] >= 0) {
        fc.add(f, "duplicate of idx[" + std::to_string(first[static_cast<std::size_t>(i)]) + "] (" +
                      std::to_string(i) + ")");
      } else {
        first[static_cast<std::size_t>(i)] = static_cast<int64_t>(j);
      }
    }
  }
  FieldCounter fl(e, field + ".lower"), fu(e, field + ".upper");
  for (std::size_t j = 0; j < b.lower.size(); ++j) {
    const double lo = b.lower[j];
    const std::string f = field + ".lower[" + std::to_string(j) + "]";
    if (std::isnan(lo)) fl.add(f, "not a number (nan); use -inf or -" + num(kNoBound) + " for no lower bound");
    else if (lo >= kNoBound) fl.add(f, "is " + num(lo) + " (no value can satisfy it)");
  }
  for (std::size_t j = 0; j < b.upper.size(); ++j) {
    const double up = b.upper[j];
    const std::string f = field + ".upper[" + std::to_string(j) + "]";
    if (std::isnan(up)) fu.add(f, "not a number (nan); use inf or " + num(kNoBound) + " for no upper bound");
    else if (up <= -kNoBound) fu.add(f, "is " + num(up) + " (no value can satisfy it)");
  }
  if (!sizes_ok) return;
  for (std::size_t j = 0; j < ni; ++j) {
    const double lo = b.lower[j], up = b.upper[j];
    if (lo > up)  // false for NaN
      fl.add(field + ".lower[" + std::to_string(j) + "]", "greater than upper (" + num(lo) + " > " + num(up) + ")");
  }
}

void check_int_range(Errors& e, const std::string& field, int64_t v, int64_t lo, int64_t hi) {
  if (v < lo || v > hi)
    e.add(field, "must be in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " + std::to_string(v));
}

/// Splits the registry's "field: reason" message.
void add_registry_error(Errors& e, const std::string& msg, const std::string& default_field) {
  const auto pos = msg.find(": ");
  if (pos == std::string::npos || pos == 0) {
    e.add(default_field, msg.empty() ? "could not be created" : msg);
  } else {
    e.add(msg.substr(0, pos), msg.substr(pos + 2));
  }
}

std::string join_names(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& n : v) s += (s.empty() ? "" : ", ") + n;
  return s;
}

/// ny_lin of (Vx, Vu) or -1 when inconsistent; no error output.
int linear_rows(const Matrix& Vx, const Matrix* Vu, const ModelInfo& info) {
  auto well_formed = [](const Matrix& m) {
    return m.rows >= 0 && m.cols >= 0 &&
           static_cast<int64_t>(m.data.size()) == static_cast<int64_t>(m.rows) * m.cols;
  };
  if (!well_formed(Vx) || (Vu && !well_formed(*Vu))) return -1;
  const bool vx_empty = Vx.rows == 0 && Vx.cols == 0;
  const bool vu_empty = !Vu || (Vu->rows == 0 && Vu->cols == 0);
  if (vx_empty && vu_empty) return 0;
  if (Vx.cols != info.nx) return -1;
  if (Vu && (Vu->rows != Vx.rows || Vu->cols != info.nu)) return -1;
  return Vx.rows;
}

}  // namespace

std::string format_errors(const std::vector<ValidationError>& errors) {
  std::string s;
  for (const auto& e : errors) {
    if (!s.empty()) s += "; ";
    s += e.field + ": " + e.reason;
  }
  return s;
}

int cost_ny(const CostDefinition& cost, const ModelInfo& info) {
  const int lin = linear_rows(cost.Vx, &cost.Vu, info);
  if (lin < 0) return -1;
  for (const auto& o : cost.outputs)
    if (info.output_index(o) < 0) return -1;
  const int64_t ny = static_cast<int64_t>(lin) + static_cast<int64_t>(cost.outputs.size());
  return ny > OcpLimits::kMaxCostRows ? -1 : static_cast<int>(ny);
}

int cost_ny_N(const CostDefinition& cost, const ModelInfo& info) {
  const int lin = linear_rows(cost.Vx_N, nullptr, info);
  if (lin < 0) return -1;
  for (const auto& o : cost.outputs_N) {
    const int j = info.output_index(o);
    if (j < 0) return -1;
    if (static_cast<std::size_t>(j) < info.output_uses_u.size() && info.output_uses_u[j]) return -1;
  }
  const int64_t ny = static_cast<int64_t>(lin) + static_cast<int64_t>(cost.outputs_N.size());
  return ny > OcpLimits::kMaxCostRows ? -1 : static_cast<int>(ny);
}

int riccati_crossover_N(int nx, int nu) {
  // Measured (CPU time per step, load 6-9; docs/qp.md): with the Riccati
  // active-set path (all factorizations in the preparation, one forward sweep
  // in the feedback) the delta robot (nx = 18, nu = 3; liftmpc-bench horizon,
  // table2 --qp) ties at N = 10 and the Riccati path is ~10 % faster at N = 20,
  // 20 % at 30, 45 % at 80; the chain (nx = 18, nu = 3, N = 15; chain --qp)
  // 0-10 % faster. (With the interior point in the feedback it was N = 100.)
  // The dense path's cost grows with N^2 nx^2 nu + (N nu)^3, the Riccati
  // path's with N (nx + nu)^3; one number for now.
  (void)nx;
  (void)nu;
  return 12;
}

namespace {

/// Bytes of heap blocks, counted as the solver's parts allocate them. Floating point,
/// so that absurd sizes cannot overflow. A block costs its payload plus the allocator's
/// overhead: glibc's chunk header, rounded to 16 bytes, and for Eigen's dynamic
/// matrices the extra bytes of Eigen's own alignment when malloc's 16 bytes are less
/// than the EIGEN_MAX_ALIGN_BYTES this build uses (64 with AVX-512).
struct Heap {
  double bytes = 0;
  static double block(double payload) { return payload <= 0 ? 0 : std::ceil((payload + 8.0) / 16.0) * 16.0; }
  /// An Eigen VectorXd / MatrixXd of n doubles (no block when n == 0).
  void eigen(double n, double count = 1) {
    if (n <= 0 || count <= 0) return;
#if EIGEN_MALLOC_ALREADY_ALIGNED
    constexpr double kAlign = 0;
#else
    constexpr double kAlign = EIGEN_MAX_ALIGN_BYTES;
#endif
    bytes += count * block(8.0 * n + kAlign);
  }
  /// A std::vector of n elements of `size` bytes each.
  void vec(double n, double size, double count = 1) {
    if (n > 0 && count > 0) bytes += count * block(n * size);
  }
};

}  // namespace

MemoryEstimate estimate_memory(const MemorySizes& z) {
  const double N = static_cast<double>(z.N), S = static_cast<double>(z.S), Ns = static_cast<double>(z.Ns);
  const double nx = static_cast<double>(z.nx), nz = static_cast<double>(z.nz), nu = static_cast<double>(z.nu);
  const double np = static_cast<double>(z.np), ny = static_cast<double>(z.ny), nyN = static_cast<double>(z.ny_N);
  const double nk = nx + nz, nw = nx + nu, n = S * nk;  // n: collocation unknowns of one step
  auto pad8 = [](double v) { return std::ceil(v / 8.0) * 8.0; };  // small_kernels.hpp pad8
  const double nkp = pad8(nk);                                     // padded leading dimension
  const double T = static_cast<double>(std::max<int64_t>(z.threads, 1));
  const double nd = static_cast<double>(z.nd), nbx = static_cast<double>(z.nbx);
  const double nbxN = static_cast<double>(z.nbx_N), nbu = static_cast<double>(z.nbu);
  constexpr double kMat = 24, kVec = 16;  // sizeof(MatrixXd), sizeof(VectorXd) inside std::vectors
  MemoryEstimate m;

  // ShootingMemory::setup: X, U, Pstage, phi, d, q, QN, qN, stage_value, dX, dU; per
  // interval the lifted memory (K: Ns S nk, K^w: Ns S nk x nw; Integrator::make_memory),
  // [A B] (nx x nw) and Q (nw x nw), each in a std::vector.
  {
    Heap h;
    h.eigen(nx * (N + 1), 2);  // X, dX
    h.eigen(nu * N, 2);        // U, dU
    h.eigen(np * (N + 1));     // Pstage
    h.eigen(nx * N, 2);        // phi, d
    h.eigen(nw * N);           // q
    h.eigen(nx * nx);          // QN
    h.eigen(nx);               // qN
    h.eigen(N + 1);            // stage_value
    h.vec(N, 48);              // mems (IntervalMemory: K, Kw, initialized)
    h.eigen(Ns * n, N);        // K
    h.eigen(Ns * n * nw, N);   // K^w
    h.vec(N, kMat, 2);         // dphi, Q
    h.eigen(nx * nw, N);       // [A_k B_k]
    h.eigen(nw * nw, N);       // Q_k
    m.shooting = h.bytes;
  }

  // One integrator per preparation thread (ShootingMemory::make_worker): the collocation
  // workspace of CollocationIntegrator's constructor, the lifted schemes' seeds, and the
  // scheme's own factors (standard.cpp, simplified_newton.cpp, single_newton.cpp).
  {
    Heap h;
    h.eigen(S, 2);                // tableau c, b
    h.eigen(S * S, 2);            // tableau A, h A
    h.eigen(S);                   // h b
    h.eigen(nk * (2 * nx + nz + nu));  // jac_raw_
    h.eigen(nk * S * (nk + nx + nu));  // jac_
    h.eigen(n);                   // f_
    h.eigen(nx, 2);               // xs_, xprev_
    h.eigen(S * nkp * n);         // D_ (block-padded)
    h.eigen(n * n, 2);            // Dlu_, the fallback PartialPivLU's matrix
    h.vec(n, 4, 2);               // its permutation and transpositions (int)
    h.vec(S, kVec);               // Dinv_
    h.eigen(nkp * nk, S);         // Dinv_ blocks
    h.eigen(S * nkp * (1 + nw));  // Xp_
    h.eigen(nkp * std::max(nk, 1 + nw));  // Tp_
    h.vec(nk, 4);                 // piv_
    h.eigen(nk, 2);               // col_, col2_
    h.eigen(nx * nw);             // Xw_
    h.eigen(n * (1 + nw), 2);     // rhs_, sol_
    const SchemeInfo* info = scheme_info(z.scheme);
    if (info != nullptr && info->lifted) {
      h.eigen(nx);                           // dx_
      h.eigen(nx * (1 + nw), 2);             // sk_, sx_
      h.eigen(nz * (1 + nw));                // sz_
      h.eigen(nu * (1 + nw));                // su_
      h.eigen(nk * (1 + nw));                // df_
      h.eigen(n * (1 + nw) + 8);             // rhsb_
      h.eigen(S * nkp * (1 + nw));           // solb_
    }
    switch (z.scheme) {
      case IntegratorScheme::STANDARD:
        h.eigen(n);       // delta_
        h.eigen(n * nw);  // Kw_
        break;
      case IntegratorScheme::SIMPLIFIED_NEWTON: {
        // Real blocks R^{-1} and complex pairs (C_r, C_i) of the transformed matrix:
        // S blocks of nkp x nk in total (one per real eigenvalue, two per complex pair).
        h.eigen(nkp * nk, S);
        h.vec(std::fmod(S, 2.0) + std::floor(S / 2.0), kVec);  // the vectors of blocks (real, complex)
        h.vec(nk, 4);                  // piv_
        h.eigen(nkp, 2);               // colr_, coli_
        h.eigen(S * nkp * (1 + nw), 2);  // rhat_, y_
        h.eigen(S * S, 2);             // V_, the transformation's V
        break;
      }
      case IntegratorScheme::SINGLE_NEWTON:
        h.eigen(nkp * nk);             // Minv_
        h.eigen(nkp * nx);             // MinvFx_
        h.vec(nk, 4);                  // piv_
        h.eigen(nkp);                  // col_
        h.eigen(S * nkp * (1 + nw), 2);  // rhat_, y_
        h.eigen(nkp * (1 + nw));       // acc_
        break;
      default: break;
    }
    m.integrators = T * h.bytes;
  }

  // StageCost::setup (Vx, Vu, W, Vx_N, W_N, Yref, yref_N) and make_scratch: per
  // thread one stage and one terminal scratch (h, hj, r, Wr, J, WJ).
  {
    Heap h;
    h.eigen(ny * nx);
    h.eigen(ny * nu);
    h.eigen(ny * ny);
    h.eigen(nyN * nx);
    h.eigen(nyN * nyN);
    h.eigen(ny * N);
    h.eigen(nyN);
    Heap w;
    w.eigen(ny, 3);           // h, r, Wr
    w.eigen(ny * nw, 3);      // hj, J, WJ
    w.eigen(nyN, 3);
    w.eigen(nyN * nw);        // terminal hj
    w.eigen(nyN * nx, 2);     // terminal J, WJ
    w.eigen(nw * nw);         // the worker's Qdummy
    w.eigen(nw);              // qdummy
    m.cost = h.bytes + T * w.bytes;
  }

  // OcpLayout::setup: lbu, ubu, Dx, Du, the constraint rows (32 bytes each), stage_row_begin.
  const double rows = std::max(N - 1, 0.0) * nbx + N * nd + nbxN;
  {
    Heap h;
    h.eigen(nu, 2);
    h.eigen(nd * nx);
    h.eigen(nd * nu);
    h.vec(rows, 32);
    h.vec(N + 2, 4);
    m.layout = h.bytes;
  }

  Heap q;
  if (!z.riccati) {
    // Condenser (condensed_path.cpp, padded storage for the register-blocked kernels:
    // ldx = pad8(nx), ldw = pad8(nw), ldu = pad8(nu)): P_k for every stage in one buffer,
    // the stage products, M_k, G (N ldx x N nu), the condensed Hessian and rows;
    // DenseQpSolver (dense_qp.cpp, qp_internal.hpp, active_set.cpp): H, L, J0 (n x n),
    // A and A' (m x n), the active set's J, R.
    const double nq = N * nu, mq = rows;
    const double ldx = pad8(nx), ldw = pad8(nw), ldu = pad8(std::max(nu, 1.0));
    q.eigen(ldx * nx * (N + 1));  // Pbuf_
    q.eigen(ldx * nw);            // PBA_
    q.eigen(ldw * nx);            // BAt_
    q.eigen(ldw * nw);            // W_
    q.eigen(ldx * nx);            // Ap_
    q.eigen(ldu * nx * N);        // Mbuf_
    q.eigen(ldu * std::max(nq, 1.0));  // Htmp_
    q.eigen(N * ldx * nq);        // G_
    q.eigen(nq * nq);             // Hc_
    q.eigen(mq * nq);             // Ac_
    q.eigen(nx * (N + 1), 2);     // dxf_, lam_
    q.eigen(nq, 4);               // g_, lb_, ub_, tmp_grad_
    q.eigen(mq, 2);               // lbA_, ubA_
    q.eigen(nx);                  // tmp_nx_
    q.eigen(nw);                  // tmp_nw_
    q.eigen(nq * nq, 3);      // QpData H, L, J0
    q.eigen(mq * nq, 2);      // QpData A, At
    q.eigen(mq);              // anorm
    q.eigen(nq * nq, 2);      // active set J_, R_
    q.eigen(nq, 5);           // d_, zstep_, r_, tmp_, tmp2_
    q.eigen(nq + 1);          // u_
    q.eigen(mq);              // Az_
    q.vec(nq + 1, 4, 5);      // act_, sgn_, iseq_, warm_act_, warm_sgn_
    q.vec(nq + mq, 4);        // state_
    q.eigen(nq, 3);           // z, yb, Hz
    q.eigen(mq, 2);           // yA, wm
  } else {
    // Riccati path (riccati_path.cpp): the stage-wise OcpQp and the RiccatiIpmSolver's
    // per-stage workspace (riccati_ipm.cpp), stage k with n_k = nw (k < N) or nx (k = N),
    // nb_k bounds and ng_k = nd general rows (k < N).
    const double stages[3][4] = {
        // count, n, nb, ng
        {1, nw, nbu, nd},                          // k = 0 (x_0 fixed: only u bounds)
        {std::max(N - 1, 0.0), nw, nbu + nbx, nd},  // k = 1..N-1
        {1, nx, nbxN, 0},                          // k = N
    };
    q.eigen(nx * nw, N);  // OcpQp BA
    q.eigen(nx, N);       // OcpQp b
    q.vec(N, kMat);
    q.vec(N, kVec);
    q.vec(N + 1, kMat, 2);  // H, C
    q.vec(N + 1, kVec, 5);  // g, lb, ub, lg, ug
    for (int si = 0; si < 3; ++si) {
      const double* st = stages[si];
      const double c = st[0], sn = st[1], nb = st[2], ng = st[3], nc = nb + ng;
      if (c <= 0) continue;
      // OcpQp: H, g, lb, ub, C, lg, ug; the dims' idxb (twice: OcpQp and the solver).
      q.eigen(sn * sn, c);
      q.eigen(sn, c);
      q.eigen(nb, 2 * c);
      q.eigen(ng * sn, c);
      q.eigen(ng, 2 * c);
      q.vec(nb, 4, 2 * c);
      // RiccatiIpmSolver::Stage (riccati_ipm.cpp): 27 vectors of nc, CS (ng x n), M_xu
      // (nx x nu), gt, m, r, bw (n), P (ldx x nx), p, t, re, bpi (nx), [A B] (ldx x nw)
      // and [A B]' (ldw x nx) for k < N, L (nu x nu), K' (nx x nu), kff (nu); the
      // solver's w, wn (n), yb (nb), yg (ng).
      const double ldx = pad8(std::max(nx, 1.0)), ldw = pad8(std::max(nw, 1.0));
      const double dyn = si < 2 ? 1.0 : 0.0;  // stages k < N
      q.eigen(nc, 27 * c);
      q.eigen(ng * sn, c);
      q.eigen(nx * nu, c);  // M_xu
      q.eigen(sn, 6 * c);
      q.eigen(ldx * nx, c);
      q.eigen(nx, 4 * c);
      q.eigen(ldx * nw, dyn * c);
      q.eigen(ldw * nx, dyn * c);
      q.eigen(nu * nu, c);
      q.eigen(nx * nu, c);
      q.eigen(nu, c);
      q.eigen(nb, c);
      q.eigen(ng, c);
      // RiccatiActiveSetSolver::Stage (riccati_active_set.cpp): lo, up, y, sb, sig,
      // ra, y0 (nc), ws, ws0 (nc ints), r, gt, dw, m, w0 (n), re, p, pi0 (nx), P,
      // [A B], [A B]' (k < N), L, K', M_xu, kff; the solver's w, yb, yg.
      q.eigen(nc, 7 * c);
      q.eigen(nc / 2, 2 * c);
      q.eigen(sn, 6 * c);
      q.eigen(nx, 3 * c);
      q.eigen(ldx * nx, c);
      q.eigen(ldx * nw, dyn * c);
      q.eigen(ldw * nx, dyn * c);
      q.eigen(nu * nu, c);
      q.eigen(nx * nu, 2 * c);
      q.eigen(nu, c);
      q.eigen(nb, c);
      q.eigen(ng, c);
    }
    q.vec(N + 1, 448);           // RiccatiActiveSetSolver::Stage structs (16 VectorXd, 2 VectorXi, 6 MatrixXd, 4 ints)
    q.vec(N + 1, kVec, 3);       // its w_, yb_, yg_
    q.vec(N, kVec, 2);           // its pi_, dpi_
    q.eigen(nx, 2 * N + 3);      // its pi_, dpi_, dx_, dx0_; the path's zero_
    {
      const double ldx = pad8(std::max(nx, 1.0)), ldw = pad8(std::max(nw, 1.0));
      q.eigen(ldx * nw);         // wPBA_
      q.eigen(ldw * nw);         // wW_
      q.eigen(nw * nw);          // wM_
      q.eigen(nx * nu);          // wVt_
      q.eigen(ldx, 3);           // wtp_, wxp_, wpp_
      q.eigen(ldw);              // wmp_
    }
    q.vec(N + 1, 760);           // the Stage structs (36 VectorXd, 7 MatrixXd, 4 ints)
    q.vec(N + 1, kVec, 4);       // w_, wn_, yb_, yg_
    q.vec(N, kVec, 2);           // pi_, pin_
    q.eigen(nx, 2 * N);          // pi_, pin_
    q.eigen(nx, 3);              // tnx_, tnx2_, dx0_
    {
      const double ldx = pad8(std::max(nx, 1.0)), ldw = pad8(std::max(nw, 1.0));
      q.eigen(ldx * nw);           // wPBA_
      q.eigen(ldw * nw);           // wW_
      q.eigen(nw * nw);            // wM_
      q.eigen(nx * nu);            // wVt_
      q.eigen(ldx, 3);             // wtp_, wxp_, wpp_
      q.eigen(ldw);                // wmp_
    }
    q.eigen(nx * (N + 1), 2);    // the path's dxf_, lam_
    q.eigen(nu);                 // gu_
    q.eigen(nx, 2);              // tmp_, dx0_
  }
  m.qp = q.bytes;
  return m;
}

OcpCheck check_ocp(const OcpDefinition& def) { return check_ocp(def, ExpressionLimits{}); }

OcpCheck check_ocp(const OcpDefinition& def, const ExpressionLimits& limits) {
  OcpCheck out;
  Errors e{out.errors};

  // --- id
  if (std::string why = id_problem(def.id); !why.empty()) e.add("id", std::move(why));

  // --- model: pre-check the parameters against the registry's ranges, then create.
  // A compiled model's name or a model carried in the definition (ModelRegistry).
  const ModelRegistry registry(limits);
  std::string resolve_error;
  const auto resolved = registry.resolve(def.model, def.model_definition, &resolve_error);
  const ModelInfo* info0 = resolved ? &resolved->info : nullptr;
  if (!info0) {
    add_registry_error(e, resolve_error, "model");
  } else {
    bool params_ok = true;
    const auto& pi = info0->parameters;
    if (!def.model_parameters.empty() && def.model_parameters.size() != pi.size()) {
      e.add("model_parameters", "expected 0 (defaults) or " + std::to_string(pi.size()) + " values for model '" +
                                    def.model + "', got " + std::to_string(def.model_parameters.size()));
      params_ok = false;
    } else {
      for (std::size_t i = 0; i < def.model_parameters.size(); ++i) {
        const double v = def.model_parameters[i];
        const std::string f = "model_parameters[" + std::to_string(i) + "]";
        switch (check_parameter(pi[i], v)) {  // the registry's rule (create_model applies it too)
          case ParameterProblem::NONE: break;
          case ParameterProblem::NOT_FINITE: e.add(f, "(" + pi[i].name + ") not finite (" + num(v) + ")"); break;
          case ParameterProblem::NOT_INTEGER: e.add(f, "(" + pi[i].name + ") must be an integer, got " + num(v)); break;
          case ParameterProblem::OUT_OF_RANGE:
            e.add(f, "(" + pi[i].name + ") " + num(v) + " outside the admissible range [" + num(pi[i].lower) + ", " +
                         num(pi[i].upper) + "]");
            break;
        }
        if (check_parameter(pi[i], v) != ParameterProblem::NONE) params_ok = false;
      }
    }
    if (params_ok) {
      std::string err;
      out.model = registry.create(*resolved, def.model_parameters, &err);
      if (!out.model) add_registry_error(e, err, "model");
      // Parameters (and x_init) that admit no consistent configuration of a compiled model.
      if (out.model && !resolved->compiled.empty()) {
        const bool x_ok = def.x_init.size() == static_cast<std::size_t>(out.model->nx());
        bool finite = x_ok;
        for (double v : def.x_init) finite = finite && std::isfinite(v);
        const std::string why = configuration_problem(resolved->compiled, def.model_parameters,
                                                      finite ? def.x_init.data() : nullptr);
        if (!why.empty()) {
          add_registry_error(e, why, "model_parameters");
          out.model.reset();
        }
      }
      // A carried model is also checked at the initial guess (x_init or 0, u_init or 0,
      // z = 0): finite residuals, derivatives and outputs; [f_xdot f_z] nonsingular.
      if (const auto* em = dynamic_cast<const ExpressionModel*>(out.model.get())) {
        const std::vector<double> x = def.x_init.size() == static_cast<std::size_t>(em->nx())
                                          ? def.x_init : std::vector<double>(em->nx(), 0.0);
        const std::vector<double> u = def.u_init.size() == static_cast<std::size_t>(em->nu())
                                          ? def.u_init : std::vector<double>(em->nu(), 0.0);
        const std::vector<double> z(em->nz(), 0.0);
        bool finite = true;
        for (double v : x) finite = finite && std::isfinite(v);
        for (double v : u) finite = finite && std::isfinite(v);
        const std::string at = def.x_init.empty() ? "x = 0 (x_init is empty)" : "x_init";
        const std::string msg = finite ? em->check_at(x.data(), z.data(), u.data(), em->parameters().data(),
                                                      "model_definition", at + (def.u_init.empty() ? ", u = 0" : ", u_init"))
                                       : "";
        if (!msg.empty()) {
          add_registry_error(e, msg, "model_definition");
          out.model.reset();
        }
      }
    }
  }

  // --- horizon
  const bool N_ok = def.N >= 1 && def.N <= OcpLimits::kMaxN;
  check_int_range(e, "N", def.N, 1, OcpLimits::kMaxN);
  if (!std::isfinite(def.Ts)) e.add("Ts", "not finite (" + num(def.Ts) + ")");
  else if (def.Ts <= 0) e.add("Ts", "must be > 0, got " + num(def.Ts));
  else if (def.Ts < OcpLimits::kMinTs || def.Ts > OcpLimits::kMaxTs)
    e.add("Ts", "must be in [" + num(OcpLimits::kMinTs) + ", " + num(OcpLimits::kMaxTs) + "] s, got " + num(def.Ts));
  if (!std::isfinite(def.sample_period)) e.add("sample_period", "not finite (" + num(def.sample_period) + ")");
  else if (def.sample_period != 0 &&
           (def.sample_period < OcpLimits::kMinTs || def.sample_period > OcpLimits::kMaxTs))
    e.add("sample_period", "must be 0 (not declared) or in [" + num(OcpLimits::kMinTs) + ", " +
                               num(OcpLimits::kMaxTs) + "] s, got " + num(def.sample_period));

  // --- integrator
  const auto& ig = def.integrator;
  const SchemeInfo* scheme = scheme_info(ig.scheme);
  if (scheme == nullptr)
    e.add("integrator.scheme", "invalid value " + std::to_string(static_cast<int32_t>(ig.scheme)) + " (known: " +
                                   enum_values_text<IntegratorScheme>() + ")");
  const bool S_ok = ig.stages >= 1 && ig.stages <= OcpLimits::kMaxStages;
  const bool Ns_ok = ig.steps >= 1 && ig.steps <= OcpLimits::kMaxSteps;
  check_int_range(e, "integrator.stages", ig.stages, 1, OcpLimits::kMaxStages);
  if (S_ok && scheme != nullptr && !scheme->supports(ig.stages))
    e.add("integrator.stages", std::string("the ") + scheme->title + " scheme supports S = " +
                                   stages_text(*scheme, " or ") + ", not " + std::to_string(ig.stages));
  check_int_range(e, "integrator.steps", ig.steps, 1, OcpLimits::kMaxSteps);
  check_int_range(e, "integrator.newton_iterations", ig.newton_iterations, 1, OcpLimits::kMaxNewtonIterations);

  // --- placement (docs/scale-out.md)
  if (def.service.size() > 255) e.add("service", "at most 255 characters, got " + std::to_string(def.service.size()));
  if (def.hot_standby != 0 && def.hot_standby != 1)
    e.add("hot_standby", "must be 0 (none) or 1 (one hot standby), got " + std::to_string(def.hot_standby));

  // --- options
  const auto& op = def.options;
  if (!is_named(op.mode))
    e.add("options.mode", "invalid value " + std::to_string(static_cast<int32_t>(op.mode)) + " (known: " +
                              enum_values_text<SolverMode>() + ")");
  check_int_range(e, "options.max_sqp_iterations", op.max_sqp_iterations, 1, OcpLimits::kMaxSqpIterations);
  if (!std::isfinite(op.sqp_tolerance) || op.sqp_tolerance <= 0)
    e.add("options.sqp_tolerance", "must be finite and > 0, got " + num(op.sqp_tolerance));
  check_int_range(e, "options.max_qp_iterations", op.max_qp_iterations, 1, OcpLimits::kMaxQpIterations);
  if (!std::isfinite(op.hessian_regularization) || op.hessian_regularization < 0)
    e.add("options.hessian_regularization", "must be finite and >= 0, got " + num(op.hessian_regularization));

  if (!out.model) {
    // Without a model there are no dimensions: only the model-independent value checks.
    check_finite_vector(e, "x_init", def.x_init);
    check_finite_vector(e, "u_init", def.u_init);
    return out;
  }

  const ModelInfo& info = out.model->info();
  const int nx = info.nx, nu = info.nu, N = def.N;
  const std::string nx_t = "nx = " + std::to_string(nx), nu_t = "nu = " + std::to_string(nu);
  out.dims.nx = nx;
  out.dims.nz = info.nz;
  out.dims.nu = nu;
  out.dims.np = info.np();
  out.dims.N = N;

  // --- cost, stage
  const auto& c = def.cost;
  int ny_lin = -1;
  {
    const bool fx = check_matrix_form(e, "cost.Vx", c.Vx);
    const bool fu = check_matrix_form(e, "cost.Vu", c.Vu);
    if (fx && fu) {
      if (c.Vx.empty() && c.Vu.empty()) {
        ny_lin = 0;
      } else {
        bool ok = true;
        if (c.Vx.cols != nx) {
          e.add("cost.Vx", "expected " + std::to_string(nx) + " columns (" + nx_t + "), got " + shape(c.Vx.rows, c.Vx.cols));
          ok = false;
        }
        if (c.Vu.rows != c.Vx.rows || c.Vu.cols != nu) {
          e.add("cost.Vu", "expected " + shape(c.Vx.rows, nu) + " (rows of cost.Vx, " + nu_t + "), got " +
                               shape(c.Vu.rows, c.Vu.cols));
          ok = false;
        }
        if (c.Vx.rows > OcpLimits::kMaxCostRows) {
          e.add("cost.Vx", "more than " + std::to_string(OcpLimits::kMaxCostRows) + " rows (" + std::to_string(c.Vx.rows) + ")");
          ok = false;
        }
        check_matrix_finite(e, "cost.Vx", c.Vx);
        check_matrix_finite(e, "cost.Vu", c.Vu);
        if (ok) ny_lin = c.Vx.rows;
      }
    }
  }
  bool outputs_ok = true;
  for (std::size_t i = 0; i < c.outputs.size(); ++i)
    if (info.output_index(c.outputs[i]) < 0) {
      e.add("cost.outputs[" + std::to_string(i) + "]",
            "unknown output '" + c.outputs[i] + "' of model '" + info.name + "' (known: " +
                (info.output_names.empty() ? std::string("none") : join_names(info.output_names)) + ")");
      outputs_ok = false;
    }
  if (c.outputs.size() > static_cast<std::size_t>(OcpLimits::kMaxCostRows)) {
    e.add("cost.outputs", "more than " + std::to_string(OcpLimits::kMaxCostRows) + " entries");
    outputs_ok = false;
  }
  int ny = -1;
  if (ny_lin >= 0 && outputs_ok) {
    const int64_t t = ny_lin + static_cast<int64_t>(c.outputs.size());
    if (t > OcpLimits::kMaxCostRows)
      e.add("cost", "ny = " + std::to_string(t) + " residual rows, more than " + std::to_string(OcpLimits::kMaxCostRows));
    else
      ny = static_cast<int>(t);
  }
  if (ny >= 0) {
    const std::string nyt = "ny = " + std::to_string(ny_lin) + " linear rows + " + std::to_string(c.outputs.size()) + " outputs";
    check_weight(e, "cost.W", c.W, ny, nyt);
    check_vector_size(e, "cost.yref", c.yref, ny, N_ok ? N : 0, "ny", "N * ny");
    out.dims.ny = ny;
  } else {
    check_matrix_form(e, "cost.W", c.W);
  }
  check_finite_vector(e, "cost.yref", c.yref);

  // --- cost, terminal
  int ny_lin_N = -1;
  if (check_matrix_form(e, "cost.Vx_N", c.Vx_N)) {
    if (c.Vx_N.empty()) {
      ny_lin_N = 0;
    } else if (c.Vx_N.cols != nx) {
      e.add("cost.Vx_N", "expected " + std::to_string(nx) + " columns (" + nx_t + "), got " + shape(c.Vx_N.rows, c.Vx_N.cols));
    } else if (c.Vx_N.rows > OcpLimits::kMaxCostRows) {
      e.add("cost.Vx_N", "more than " + std::to_string(OcpLimits::kMaxCostRows) + " rows (" + std::to_string(c.Vx_N.rows) + ")");
    } else {
      ny_lin_N = c.Vx_N.rows;
    }
    check_matrix_finite(e, "cost.Vx_N", c.Vx_N);
  }
  bool outputs_N_ok = c.outputs_N.size() <= static_cast<std::size_t>(OcpLimits::kMaxCostRows);
  if (!outputs_N_ok) e.add("cost.outputs_N", "more than " + std::to_string(OcpLimits::kMaxCostRows) + " entries");
  for (std::size_t i = 0; outputs_N_ok && i < c.outputs_N.size(); ++i) {
    const int j = info.output_index(c.outputs_N[i]);
    const std::string f = "cost.outputs_N[" + std::to_string(i) + "]";
    if (j < 0) {
      e.add(f, "unknown output '" + c.outputs_N[i] + "' of model '" + info.name + "' (known: " +
                   (info.output_names.empty() ? std::string("none") : join_names(info.output_names)) + ")");
      outputs_N_ok = false;
    } else if (static_cast<std::size_t>(j) < info.output_uses_u.size() && info.output_uses_u[j]) {
      e.add(f, "output '" + c.outputs_N[i] + "' depends on u, which the terminal stage does not have");
      outputs_N_ok = false;
    }
  }
  if (ny_lin_N >= 0 && outputs_N_ok) {
    const int64_t t = ny_lin_N + static_cast<int64_t>(c.outputs_N.size());
    if (t > OcpLimits::kMaxCostRows) {
      e.add("cost", "ny_N = " + std::to_string(t) + " terminal rows, more than " + std::to_string(OcpLimits::kMaxCostRows));
    } else {
      const int ny_N = static_cast<int>(t);
      const std::string t_text = "ny_N = " + std::to_string(ny_lin_N) + " linear rows + " +
                                 std::to_string(c.outputs_N.size()) + " outputs";
      check_weight(e, "cost.W_N", c.W_N, ny_N, t_text);
      check_vector_size(e, "cost.yref_N", c.yref_N, ny_N, 0, "ny_N", "");
      out.dims.ny_N = ny_N;
    }
  } else {
    check_matrix_form(e, "cost.W_N", c.W_N);
  }
  check_finite_vector(e, "cost.yref_N", c.yref_N);
  if (ny == 0 && out.dims.ny_N == 0 && std::isfinite(op.hessian_regularization) && op.hessian_regularization == 0)
    e.add("cost", "the cost is empty (ny = ny_N = 0) and options.hessian_regularization = 0: the QP would be singular");

  // --- constraints
  const auto& k = def.constraints;
  check_bounds(e, "constraints.x", k.x, nx, nx_t);
  check_bounds(e, "constraints.u", k.u, nu, nu_t);
  check_bounds(e, "constraints.x_N", k.x_N, nx, nx_t);
  int64_t nd = 0;
  if (check_matrix_form(e, "constraints.D", k.D)) {
    if (k.D.empty()) {
      if (!k.lower_D.empty() || !k.upper_D.empty())
        e.add("constraints.lower_D", "given without constraints.D (expected 0 values, got " +
                                         std::to_string(k.lower_D.size()) + " lower and " +
                                         std::to_string(k.upper_D.size()) + " upper)");
    } else {
      nd = k.D.rows;
      if (k.D.cols != nx + nu)
        e.add("constraints.D", "expected " + std::to_string(nx + nu) + " columns (nx + nu), got " + shape(k.D.rows, k.D.cols));
      check_matrix_finite(e, "constraints.D", k.D);
      // lower_D / upper_D as bounds on the nd rows (idx = 0..nd-1 implicitly).
      Bounds b;
      bool sizes = true;
      if (static_cast<int64_t>(k.lower_D.size()) != nd) {
        e.add("constraints.lower_D", "expected " + std::to_string(nd) + " values (rows of D), got " + std::to_string(k.lower_D.size()));
        sizes = false;
      }
      if (static_cast<int64_t>(k.upper_D.size()) != nd) {
        e.add("constraints.upper_D", "expected " + std::to_string(nd) + " values (rows of D), got " + std::to_string(k.upper_D.size()));
        sizes = false;
      }
      FieldCounter fl(e, "constraints.lower_D"), fu(e, "constraints.upper_D");
      for (std::size_t j = 0; j < k.lower_D.size(); ++j) {
        const double lo = k.lower_D[j];
        if (std::isnan(lo)) fl.add("constraints.lower_D[" + std::to_string(j) + "]", "not a number (nan)");
        else if (lo >= kNoBound) fl.add("constraints.lower_D[" + std::to_string(j) + "]", "is " + num(lo) + " (no value can satisfy it)");
        if (sizes && lo > k.upper_D[j])
          fl.add("constraints.lower_D[" + std::to_string(j) + "]", "greater than upper (" + num(lo) + " > " + num(k.upper_D[j]) + ")");
      }
      for (std::size_t j = 0; j < k.upper_D.size(); ++j) {
        const double up = k.upper_D[j];
        if (std::isnan(up)) fu.add("constraints.upper_D[" + std::to_string(j) + "]", "not a number (nan)");
        else if (up <= -kNoBound) fu.add("constraints.upper_D[" + std::to_string(j) + "]", "is " + num(up) + " (no value can satisfy it)");
      }
    }
  }

  // --- initial guesses
  if (!def.x_init.empty() && static_cast<int64_t>(def.x_init.size()) != nx)
    e.add("x_init", "expected 0 or " + std::to_string(nx) + " values (" + nx_t + "), got " + std::to_string(def.x_init.size()));
  check_finite_vector(e, "x_init", def.x_init);
  if (!def.u_init.empty() && static_cast<int64_t>(def.u_init.size()) != nu)
    e.add("u_init", "expected 0 or " + std::to_string(nu) + " values (" + nu_t + "), got " + std::to_string(def.u_init.size()));
  check_finite_vector(e, "u_init", def.u_init);

  // --- memory estimate (only when the sizes it uses are themselves valid)
  if (N_ok && S_ok && Ns_ok) {
    MemorySizes z;
    z.N = N;
    z.S = ig.stages;
    z.Ns = ig.steps;
    z.nx = nx;
    z.nz = info.nz;
    z.nu = nu;
    z.np = info.np();
    z.ny = std::max(ny, 0);
    z.ny_N = std::max(out.dims.ny_N, 0);
    z.nbx = static_cast<int64_t>(k.x.idx.size());
    z.nbx_N = static_cast<int64_t>(k.x_N.idx.size());
    z.nbu = static_cast<int64_t>(k.u.idx.size());
    z.nd = nd;
    if (scheme != nullptr) z.scheme = ig.scheme;
    z.riccati = N >= riccati_crossover_N(static_cast<int>(nx), static_cast<int>(nu));  // ExecutionOptions AUTO
    const double bytes = estimate_memory(z).total();
    out.memory_bytes = bytes;
    if (bytes > OcpLimits::kMaxMemoryBytes)
      e.add("N", "the problem is too large: estimated solver memory " + num(std::round(bytes / 1e6)) +
                     " MB (N = " + std::to_string(N) + ", S = " + std::to_string(ig.stages) + ", N_s = " +
                     std::to_string(ig.steps) + ", nx = " + std::to_string(nx) + ", nz = " + std::to_string(info.nz) +
                     ", nu = " + std::to_string(nu) + ") exceeds the limit of " +
                     num(OcpLimits::kMaxMemoryBytes / 1e6) + " MB");
  }
  return out;
}

std::vector<ValidationError> validate_estimate(const StateEstimate& est, const OcpDimensions& d) {
  std::vector<ValidationError> errs;
  Errors e{errs};
  if (static_cast<int64_t>(est.x0.size()) != d.nx)
    e.add("x0", "expected " + std::to_string(d.nx) + " values (nx), got " + std::to_string(est.x0.size()));
  check_finite_vector(e, "x0", est.x0);
  check_vector_size(e, "yref", est.yref, d.ny, d.N, "ny", "N * ny");
  check_finite_vector(e, "yref", est.yref);
  check_vector_size(e, "yref_N", est.yref_N, d.ny_N, 0, "ny_N", "");
  check_finite_vector(e, "yref_N", est.yref_N);
  if (d.np == 0) {
    if (!est.parameters.empty())
      e.add("parameters", "the model has no parameters (np = 0), got " + std::to_string(est.parameters.size()) + " values");
  } else {
    check_vector_size(e, "parameters", est.parameters, d.np, d.N + 1, "np", "(N + 1) * np");
  }
  check_finite_vector(e, "parameters", est.parameters);
  return errs;
}

}  // namespace liftmpc
