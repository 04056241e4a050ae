// ExpressionModel: evaluation of compiled expression programs (see expression_model.hpp).
#include "liftmpc/expression/expression_model.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>

namespace liftmpc {

namespace {

constexpr int kStackSlots = 1024;

struct ExprWorkspace final : ModelWorkspace {
  std::vector<double> rslots, rpartials, rgrad_states, rgrad_all;
  std::vector<double> oslots, opartials, ograd_states, ograd_all;
  std::vector<double> rjac_T, ojac_T;  // tangent lanes seeded by column color (persistent)
  std::vector<double> rdir_T;          // tangent lanes of the directional derivatives
  std::vector<double> rsym, osym;      // slots of the symbolic Jacobian tapes
  bool rsym_valid = false;             // rsym holds an evaluation (at its input slots)
  std::vector<double> seeds_T;         // seeds, one row of kMaxLanes per Jacobian column
  std::vector<double> sym_out;         // nk rows of kMaxLanes: J seeds before the transposition
};

// df(:, c0 + d) = J seeds(:, d), d < cn, with J the symbolic Jacobian's entries (values in
// the slots s) and the seeds transposed into rows of K lanes (one per column of J): per
// row of J, a K-lane multiply-add per entry.
// Four lanes (explicit vectors: the compiler would otherwise vectorize across the entries
// with gathers).
typedef double v4d __attribute__((vector_size(32)));

template <int K>
void apply_sparse(const expr::SymbolicJacobian& J, const double* s, const double* __restrict seedT, int c0,
                  int cn, double* __restrict out, double* __restrict df) {
  constexpr int V = K / 4;
  const int nk = J.rows;
  const std::int32_t* root = J.tape.root_slot.data() + nk;
  const std::int32_t* col = J.col.data();
  for (int r = 0; r < nk; ++r) {
    v4d acc[V];
    for (int j = 0; j < V; ++j) acc[j] = v4d{0.0, 0.0, 0.0, 0.0};
    for (int e = J.row_begin[r]; e < J.row_begin[r + 1]; ++e) {
      const double v = s[root[e]];
      const v4d vv = {v, v, v, v};
      const double* t = seedT + static_cast<std::ptrdiff_t>(col[e]) * K;
      for (int j = 0; j < V; ++j) {
        v4d tj;
        std::memcpy(&tj, t + 4 * j, sizeof tj);
        acc[j] += vv * tj;
      }
    }
    for (int j = 0; j < V; ++j) std::memcpy(out + static_cast<std::ptrdiff_t>(r) * K + 4 * j, &acc[j], sizeof acc[j]);
  }
  for (int d = 0; d < cn; ++d) {
    double* __restrict o = df + static_cast<std::ptrdiff_t>(c0 + d) * nk;
    for (int r = 0; r < nk; ++r) o[r] = out[static_cast<std::ptrdiff_t>(r) * K + d];
  }
}

// out[r 8 + l] = (J seeds)(r, l) with seeds[c 8 + l] (one row of 8 lanes per Jacobian
// column): the lane layout of Model::residual_directional_lanes.
void apply_lanes8(const expr::SymbolicJacobian& J, const double* s, const double* __restrict seeds,
                  double* __restrict out) {
  const int nk = J.rows;
  const std::int32_t* root = J.tape.root_slot.data() + nk;
  const std::int32_t* col = J.col.data();
  for (int r = 0; r < nk; ++r) {
    v4d a0 = {0.0, 0.0, 0.0, 0.0}, a1 = a0;
    for (int e = J.row_begin[r]; e < J.row_begin[r + 1]; ++e) {
      const double v = s[root[e]];
      const v4d vv = {v, v, v, v};
      const double* t = seeds + static_cast<std::ptrdiff_t>(col[e]) * 8;
      v4d t0, t1;
      std::memcpy(&t0, t, sizeof t0);
      std::memcpy(&t1, t + 4, sizeof t1);
      a0 += vv * t0;
      a1 += vv * t1;
    }
    std::memcpy(out + static_cast<std::ptrdiff_t>(r) * 8, &a0, sizeof a0);
    std::memcpy(out + static_cast<std::ptrdiff_t>(r) * 8 + 4, &a1, sizeof a1);
  }
}

void apply_sparse(int K, const expr::SymbolicJacobian& J, const double* s, const double* seedT, int c0, int cn,
                  double* out, double* df) {
  switch (K) {
    case 4: apply_sparse<4>(J, s, seedT, c0, cn, out, df); break;
    case 8: apply_sparse<8>(J, s, seedT, c0, cn, out, df); break;
    case 16: apply_sparse<16>(J, s, seedT, c0, cn, out, df); break;
    case 24: apply_sparse<24>(J, s, seedT, c0, cn, out, df); break;
    default: apply_sparse<32>(J, s, seedT, c0, cn, out, df); break;
  }
}

// rows[i K + d] = S[i + d n], i < n, d < cn: four rows of S at a time (four streams of
// stores instead of n).
void transpose_seeds(const double* __restrict S, int n, int cn, int K, double* __restrict rows) {
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    double* __restrict r0 = rows + static_cast<std::ptrdiff_t>(i) * K;
    for (int d = 0; d < cn; ++d) {
      const double* s = S + static_cast<std::ptrdiff_t>(d) * n + i;
      r0[d] = s[0];
      r0[K + d] = s[1];
      r0[2 * K + d] = s[2];
      r0[3 * K + d] = s[3];
    }
  }
  for (; i < n; ++i)
    for (int d = 0; d < cn; ++d) rows[static_cast<std::ptrdiff_t>(i) * K + d] = S[static_cast<std::ptrdiff_t>(d) * n + i];
}

// Writes a symbolic Jacobian's entries (values in the slots s) into a dense column-major
// matrix with leading dimension J.rows.
void scatter_symbolic(const expr::SymbolicJacobian& J, const double* s, double* jac) {
  const int rows = J.rows;
  std::fill(jac, jac + static_cast<std::size_t>(rows) * J.n_columns, 0.0);
  const std::int32_t* root = J.tape.root_slot.data() + rows;
  for (int r = 0; r < rows; ++r)
    for (int e = J.row_begin[r]; e < J.row_begin[r + 1]; ++e)
      jac[static_cast<std::size_t>(J.col[e]) * rows + r] = s[root[e]];
}

void tangents(const expr::Tape& t, int K, double* s, double* T) {
  switch (K) {
    case 4: t.forward_tangents<4>(s, T); break;
    case 8: t.forward_tangents<8>(s, T); break;
    case 16: t.forward_tangents<16>(s, T); break;
    case 24: t.forward_tangents<24>(s, T); break;
    default: t.forward_tangents<32>(s, T); break;
  }
}

// T (n_slots x K) with a 1 in lane color[c] of the slot of every colored column c.
std::vector<double> color_seeds(const expr::Tape& t, const std::vector<std::int32_t>& color, int colors,
                                const std::vector<int>& slot_of_col) {
  if (colors > expr::kMaxLanes) return {};
  const int K = expr::lanes_for(colors);
  std::vector<double> T(static_cast<std::size_t>(std::max(t.n_slots, 1)) * K, 0.0);
  for (std::size_t c = 0; c < color.size(); ++c)
    if (color[c] >= 0) T[static_cast<std::size_t>(slot_of_col[c]) * K + color[c]] = 1.0;
  return T;
}

// jac (ld rows, column-major) from the color lanes of the root slots.
void scatter_colored(const expr::Tape& t, const expr::GradPlan& plan, const std::vector<std::int32_t>& color,
                     int K, const double* T, int ld, double* jac) {
  std::fill(jac, jac + static_cast<std::size_t>(ld) * plan.n_columns, 0.0);
  const int rows = static_cast<int>(plan.row_begin.size()) - 1;
  for (int r = 0; r < rows; ++r) {
    const double* tr = T + static_cast<std::size_t>(t.root_slot[r]) * K;
    for (int e = plan.row_begin[r]; e < plan.row_begin[r + 1]; ++e) {
      const int c = plan.entry_col[e];
      jac[static_cast<std::size_t>(c) * ld + r] = tr[color[c]];
    }
  }
}

std::vector<double> seeded(const expr::GradPlan& p) {
  std::vector<double> g(static_cast<std::size_t>(std::max(p.n_grad, 1)), 0.0);
  std::fill(g.begin(), g.begin() + p.n_seed, 1.0);
  return g;
}

// Places [xdot | x | z | u | p] into the input slots (nullptr blocks are left alone).
void load(double* s, int nx, int nz, int nu, int np, const double* xdot, const double* x,
          const double* z, const double* u, const double* p) {
  if (xdot) std::copy(xdot, xdot + nx, s);
  if (x) std::copy(x, x + nx, s + nx);
  if (z) std::copy(z, z + nz, s + 2 * nx);
  if (u) std::copy(u, u + nu, s + 2 * nx + nz);
  if (p) std::copy(p, p + np, s + 2 * nx + nz + nu);
}

// Whether the input slots already hold [xdot | x | z | u | p] bit for bit (nullptr blocks,
// which load() leaves alone, count as equal).
bool same_inputs(const double* s, int nx, int nz, int nu, int np, const double* xdot, const double* x,
                 const double* z, const double* u, const double* p) {
  auto eq = [](const double* slots, const double* v, int n) {
    return v == nullptr || std::memcmp(slots, v, sizeof(double) * static_cast<std::size_t>(n)) == 0;
  };
  return eq(s, xdot, nx) && eq(s + nx, x, nx) && eq(s + 2 * nx, z, nz) && eq(s + 2 * nx + nz, u, nu) &&
         eq(s + 2 * nx + nz + nu, p, np);
}

// Writes a plan's sparse rows into a dense column-major matrix (ld rows).
void scatter(const expr::GradPlan& plan, const double* grad, int ld, double* jac) {
  std::fill(jac, jac + static_cast<std::size_t>(ld) * plan.n_columns, 0.0);
  const int rows = static_cast<int>(plan.row_begin.size()) - 1;
  for (int r = 0; r < rows; ++r)
    for (int e = plan.row_begin[r]; e < plan.row_begin[r + 1]; ++e)
      jac[static_cast<std::size_t>(plan.entry_col[e]) * ld + r] = grad[plan.entry_grad[e]];
}

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace

ExpressionModel::ExpressionModel(std::shared_ptr<const expr::CompiledModel> program,
                                 const std::vector<double>& params)
    : prog_(std::move(program)) {
  info_ = prog_->info;
  params_ = params.empty() ? info_.default_parameters() : params;
}

std::unique_ptr<ExpressionModel> ExpressionModel::create(const ModelDefinition& def,
                                                         const std::vector<double>& params,
                                                         std::string* error,
                                                         const ExpressionLimits& limits,
                                                         const std::string& prefix) {
  auto prog = compile_model(def, error, limits, prefix);
  if (!prog) return nullptr;
  const auto& pi = prog->info.parameters;
  if (!params.empty()) {
    if (params.size() != pi.size()) {
      if (error)
        *error = "model_parameters: expected 0 (defaults) or " + std::to_string(pi.size()) +
                 " values, got " + std::to_string(params.size());
      return nullptr;
    }
    for (std::size_t i = 0; i < params.size(); ++i) {
      const std::string f = "model_parameters[" + std::to_string(i) + "] (" + pi[i].name + ")";
      if (!std::isfinite(params[i]) || params[i] < pi[i].lower || params[i] > pi[i].upper) {
        if (error)
          *error = f + ": " + num(params[i]) + " outside the admissible range [" + num(pi[i].lower) +
                   ", " + num(pi[i].upper) + "]";
        return nullptr;
      }
    }
  }
  return std::make_unique<ExpressionModel>(std::move(prog), params);
}

std::unique_ptr<ModelWorkspace> ExpressionModel::make_workspace() const {
  auto ws = std::make_unique<ExprWorkspace>();
  const auto& P = *prog_;
  ws->rslots.assign(static_cast<std::size_t>(P.residual.n_slots), 0.0);
  ws->rpartials.assign(2 * P.residual.ins.size() + 2, 0.0);
  ws->rgrad_states = seeded(P.residual_states);
  ws->rgrad_all = seeded(P.residual_all);
  ws->oslots.assign(static_cast<std::size_t>(std::max(P.outputs.n_slots, 1)), 0.0);
  ws->opartials.assign(2 * P.outputs.ins.size() + 2, 0.0);
  ws->ograd_states = seeded(P.outputs_states);
  ws->ograd_all = seeded(P.outputs_all);
  const int nx_ = nx(), nz_ = nz(), nu_ = nu();
  std::vector<int> rslot(static_cast<std::size_t>(n_jac_cols())), oslot(static_cast<std::size_t>(nx_ + nu_));
  for (int c = 0; c < n_jac_cols(); ++c) rslot[c] = c;
  for (int c = 0; c < nx_ + nu_; ++c) oslot[c] = c < nx_ ? nx_ + c : 2 * nx_ + nz_ + (c - nx_);
  ws->rjac_T = color_seeds(P.residual, P.residual_color, P.residual_colors, rslot);
  ws->ojac_T = color_seeds(P.outputs, P.outputs_color, P.outputs_colors, oslot);
  ws->rdir_T.assign(static_cast<std::size_t>(std::max(P.residual.n_slots, 1)) * expr::kMaxLanes, 0.0);
  if (!P.residual_sym.empty()) {
    ws->rsym.assign(static_cast<std::size_t>(std::max(P.residual_sym.tape.n_slots, 1)), 0.0);
    ws->seeds_T.assign(static_cast<std::size_t>(n_jac_cols()) * expr::kMaxLanes, 0.0);
    ws->sym_out.assign(static_cast<std::size_t>(nk()) * expr::kMaxLanes, 0.0);
  }
  if (!P.outputs_sym.empty())
    ws->osym.assign(static_cast<std::size_t>(std::max(P.outputs_sym.tape.n_slots, 1)), 0.0);
  return ws;
}

void ExpressionModel::residual(const double* xdot, const double* x, const double* z,
                               const double* u, const double* p, double* f) const {
  const expr::Tape& t = prog_->residual;
  double stack[kStackSlots];
  double* s = stack;
  if (t.n_slots > kStackSlots) {
    thread_local std::vector<double> big;
    if (big.size() < static_cast<std::size_t>(t.n_slots)) big.resize(static_cast<std::size_t>(t.n_slots));
    s = big.data();
  }
  load(s, nx(), nz(), nu(), np(), xdot, x, z, u, p);
  t.forward(s);
  const int nk_ = nk();
  for (int r = 0; r < nk_; ++r) f[r] = s[t.root_slot[r]];
}

void ExpressionModel::residual_jacobian(const double* xdot, const double* x, const double* z,
                                        const double* u, const double* p, double* f, double* jac,
                                        ModelWorkspace& wsb) const {
  auto& ws = static_cast<ExprWorkspace&>(wsb);
  const int nk_ = nk();
  if (const auto& J = prog_->residual_sym; !J.empty()) {
    double* s = ws.rsym.data();
    load(s, nx(), nz(), nu(), np(), xdot, x, z, u, p);
    J.tape.forward(s);
    ws.rsym_valid = true;
    for (int r = 0; r < nk_; ++r) f[r] = s[J.tape.root_slot[r]];
    scatter_symbolic(J, s, jac);
    return;
  }
  const expr::Tape& t = prog_->residual;
  double* s = ws.rslots.data();
  load(s, nx(), nz(), nu(), np(), xdot, x, z, u, p);
  if (!ws.rjac_T.empty()) {
    const int K = expr::lanes_for(prog_->residual_colors);
    tangents(t, K, s, ws.rjac_T.data());
    for (int r = 0; r < nk_; ++r) f[r] = s[t.root_slot[r]];
    scatter_colored(t, prog_->residual_states, prog_->residual_color, K, ws.rjac_T.data(), nk_, jac);
    return;
  }
  t.forward_partials(s, ws.rpartials.data());
  for (int r = 0; r < nk_; ++r) f[r] = s[t.root_slot[r]];
  prog_->residual_states.propagate(ws.rpartials.data(), ws.rgrad_states.data());
  scatter(prog_->residual_states, ws.rgrad_states.data(), nk_, jac);
}

void ExpressionModel::residual_jacobian_full(const double* xdot, const double* x, const double* z,
                                             const double* u, const double* p, double* f,
                                             double* jac, ModelWorkspace& wsb) const {
  auto& ws = static_cast<ExprWorkspace&>(wsb);
  const expr::Tape& t = prog_->residual;
  double* s = ws.rslots.data();
  load(s, nx(), nz(), nu(), np(), xdot, x, z, u, p);
  t.forward_partials(s, ws.rpartials.data());
  const int nk_ = nk();
  for (int r = 0; r < nk_; ++r) f[r] = s[t.root_slot[r]];
  prog_->residual_all.propagate(ws.rpartials.data(), ws.rgrad_all.data());
  scatter(prog_->residual_all, ws.rgrad_all.data(), nk_, jac);
}

void ExpressionModel::residual_directional(const double* xdot, const double* x, const double* z,
                                           const double* u, const double* p, int ndir,
                                           const double* dxdot, const double* dx, const double* dz,
                                           const double* du, double* f, double* df,
                                           ModelWorkspace& wsb) const {
  auto& ws = static_cast<ExprWorkspace&>(wsb);
  const expr::Tape& t = prog_->residual;
  double* s = ws.rslots.data();
  const int nk_ = nk();
  if (ndir <= 0) {
    load(s, nx(), nz(), nu(), np(), xdot, x, z, u, p);
    t.forward(s);
    for (int r = 0; r < nk_; ++r) f[r] = s[t.root_slot[r]];
    return;
  }
  const double* seeds[4] = {dxdot, dx, dz, du};
  const int ld[4] = {nx(), nx(), nz(), nu()};
  const int first[4] = {0, nx(), 2 * nx(), 2 * nx() + nz()};
  if (const auto& J = prog_->residual_sym; !J.empty()) {
    // The symbolic Jacobian's entries (one scalar pass), times the seeds.
    // Unless the workspace holds this very point already (the integrators ask for the
    // Jacobian and then the directional derivatives at a stage point: one pass for both).
    double* sj = ws.rsym.data();
    if (!ws.rsym_valid || !same_inputs(sj, nx(), nz(), nu(), np(), xdot, x, z, u, p)) {
      load(sj, nx(), nz(), nu(), np(), xdot, x, z, u, p);
      J.tape.forward(sj);
      ws.rsym_valid = true;
    }
    double* ST = ws.seeds_T.data();
    for (int c0 = 0; c0 < ndir; c0 += expr::kMaxLanes) {
      const int cn = std::min(expr::kMaxLanes, ndir - c0);
      const int K = expr::lanes_for(cn);
      // Seeds transposed: row c (a Jacobian column) holds its cn directions, zero-padded.
      for (int b = 0; b < 4; ++b) {
        const double* sd = seeds[b];
        double* rows = ST + static_cast<std::size_t>(first[b]) * K;
        const int n = ld[b];
        if (sd) transpose_seeds(sd + static_cast<std::size_t>(c0) * n, n, cn, K, rows);
        const int z0 = sd ? cn : 0;  // lanes [z0, K) of every row are zero (a plain loop: 0-4 lanes)
        for (int i = 0; i < n; ++i)
          for (int d = z0; d < K; ++d) rows[static_cast<std::size_t>(i) * K + d] = 0.0;
      }
      apply_sparse(K, J, sj, ST, c0, cn, ws.sym_out.data(), df);
    }
    for (int r = 0; r < nk_; ++r) f[r] = sj[J.tape.root_slot[r]];
    return;
  }
  // Forward mode vectorized over the directions, in chunks of at most kMaxLanes.
  load(s, nx(), nz(), nu(), np(), xdot, x, z, u, p);
  const int P0 = 2 * nx() + nz() + nu(), base = t.const_slot0 + static_cast<int>(t.constants.size());
  double* T = ws.rdir_T.data();
  for (int c0 = 0; c0 < ndir; c0 += expr::kMaxLanes) {
    const int cn = std::min(expr::kMaxLanes, ndir - c0);
    const int K = expr::lanes_for(cn);
    for (int b = 0; b < 4; ++b) {
      const double* sd = seeds[b];
      for (int i = 0; i < ld[b]; ++i) {
        double* row = T + static_cast<std::size_t>(first[b] + i) * K;
        if (sd == nullptr) {
          std::fill(row, row + K, 0.0);
          continue;
        }
        const double* si = sd + i + static_cast<std::size_t>(c0) * ld[b];
        for (int d = 0; d < cn; ++d) row[d] = si[static_cast<std::size_t>(d) * ld[b]];
        std::fill(row + cn, row + K, 0.0);
      }
    }
    std::fill(T + static_cast<std::size_t>(P0) * K, T + static_cast<std::size_t>(base) * K, 0.0);
    tangents(t, K, s, T);
    for (int d = 0; d < cn; ++d) {
      double* out = df + static_cast<std::size_t>(c0 + d) * nk_;
      for (int r = 0; r < nk_; ++r) out[r] = T[static_cast<std::size_t>(t.root_slot[r]) * K + d];
    }
  }
  for (int r = 0; r < nk_; ++r) f[r] = s[t.root_slot[r]];
}

bool ExpressionModel::residual_directional_lanes(const double* xdot, const double* x, const double* z,
                                                 const double* u, const double* p, int nchunk,
                                                 const double* seeds, double* f, double* df,
                                                 ModelWorkspace& wsb) const {
  const auto& J = prog_->residual_sym;
  if (J.empty()) return false;
  auto& ws = static_cast<ExprWorkspace&>(wsb);
  double* sj = ws.rsym.data();
  if (!ws.rsym_valid || !same_inputs(sj, nx(), nz(), nu(), np(), xdot, x, z, u, p)) {
    load(sj, nx(), nz(), nu(), np(), xdot, x, z, u, p);
    J.tape.forward(sj);
    ws.rsym_valid = true;
  }
  const int nk_ = nk(), nc = n_jac_cols();
  for (int c = 0; c < nchunk; ++c)
    apply_lanes8(J, sj, seeds + static_cast<std::ptrdiff_t>(c) * nc * 8, df + static_cast<std::ptrdiff_t>(c) * nk_ * 8);
  for (int r = 0; r < nk_; ++r) f[r] = sj[J.tape.root_slot[r]];
  return true;
}

void ExpressionModel::outputs(const double* x, const double* u, const double* p, double* y) const {
  const expr::Tape& t = prog_->outputs;
  const int ny_ = ny();
  if (ny_ == 0) return;
  double stack[kStackSlots];
  double* s = stack;
  if (t.n_slots > kStackSlots) {
    thread_local std::vector<double> big;
    if (big.size() < static_cast<std::size_t>(t.n_slots)) big.resize(static_cast<std::size_t>(t.n_slots));
    s = big.data();
  }
  load(s, nx(), nz(), nu(), np(), nullptr, x, nullptr, u, p);
  t.forward(s);
  for (int r = 0; r < ny_; ++r) y[r] = s[t.root_slot[r]];
}

void ExpressionModel::outputs_jacobian(const double* x, const double* u, const double* p, double* y,
                                       double* jac, ModelWorkspace& wsb) const {
  auto& ws = static_cast<ExprWorkspace&>(wsb);
  const expr::Tape& t = prog_->outputs;
  const int ny_ = ny();
  if (ny_ == 0) return;
  if (const auto& J = prog_->outputs_sym; !J.empty()) {
    double* s = ws.osym.data();
    load(s, nx(), nz(), nu(), np(), nullptr, x, nullptr, u, p);
    J.tape.forward(s);
    for (int r = 0; r < ny_; ++r) y[r] = s[J.tape.root_slot[r]];
    scatter_symbolic(J, s, jac);
    return;
  }
  double* s = ws.oslots.data();
  load(s, nx(), nz(), nu(), np(), nullptr, x, nullptr, u, p);
  if (!ws.ojac_T.empty()) {
    const int K = expr::lanes_for(prog_->outputs_colors);
    tangents(t, K, s, ws.ojac_T.data());
    for (int r = 0; r < ny_; ++r) y[r] = s[t.root_slot[r]];
    scatter_colored(t, prog_->outputs_states, prog_->outputs_color, K, ws.ojac_T.data(), ny_, jac);
    return;
  }
  t.forward_partials(s, ws.opartials.data());
  for (int r = 0; r < ny_; ++r) y[r] = s[t.root_slot[r]];
  prog_->outputs_states.propagate(ws.opartials.data(), ws.ograd_states.data());
  scatter(prog_->outputs_states, ws.ograd_states.data(), ny_, jac);
}

void ExpressionModel::outputs_jacobian_full(const double* x, const double* u, const double* p,
                                            double* y, double* jac, ModelWorkspace& wsb) const {
  auto& ws = static_cast<ExprWorkspace&>(wsb);
  const expr::Tape& t = prog_->outputs;
  const int ny_ = ny();
  if (ny_ == 0) return;
  double* s = ws.oslots.data();
  load(s, nx(), nz(), nu(), np(), nullptr, x, nullptr, u, p);
  t.forward_partials(s, ws.opartials.data());
  for (int r = 0; r < ny_; ++r) y[r] = s[t.root_slot[r]];
  prog_->outputs_all.propagate(ws.opartials.data(), ws.ograd_all.data());
  scatter(prog_->outputs_all, ws.ograd_all.data(), ny_, jac);
}

std::string ExpressionModel::check_at(const double* x, const double* z, const double* u,
                                      const double* p, const std::string& prefix,
                                      const std::string& where) const {
  const int nx_ = nx(), nz_ = nz(), nk_ = nk(), ny_ = ny();
  std::vector<double> xdot(static_cast<std::size_t>(nx_), 0.0), f(static_cast<std::size_t>(nk_)),
      jac(static_cast<std::size_t>(nk_) * n_jac_cols()), y(static_cast<std::size_t>(ny_));
  auto ws = make_workspace();
  residual_jacobian(xdot.data(), x, z, u, p, f.data(), jac.data(), *ws);
  for (int r = 0; r < nk_; ++r) {
    if (!std::isfinite(f[r]))
      return prefix + ".equations[" + std::to_string(r) + "]: evaluates to " + num(f[r]) + " at " + where;
    for (int c = 0; c < n_jac_cols(); ++c)
      if (!std::isfinite(jac[static_cast<std::size_t>(c) * nk_ + r]))
        return prefix + ".equations[" + std::to_string(r) + "]: its derivative is not finite at " + where;
  }
  if (ny_ > 0) {
    outputs(x, u, p, y.data());
    for (int r = 0; r < ny_; ++r)
      if (!std::isfinite(y[r]))
        return prefix + ".outputs[" + std::to_string(r) + "] (" + info_.output_names[r] + "): evaluates to " +
               num(y[r]) + " at " + where;
  }
  // [f_xdot f_z] must be nonsingular (index 1).
  Eigen::MatrixXd K(nk_, nk_);
  for (int c = 0; c < nx_; ++c)
    for (int r = 0; r < nk_; ++r) K(r, c) = jac[static_cast<std::size_t>(c) * nk_ + r];
  for (int c = 0; c < nz_; ++c)
    for (int r = 0; r < nk_; ++r) K(r, nx_ + c) = jac[static_cast<std::size_t>(2 * nx_ + c) * nk_ + r];
  Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
  lu.setThreshold(1e-12);
  if (lu.rank() < nk_)
    return prefix + ".equations: the Jacobian with respect to (der(x), z) is singular at " + where +
           " (rank " + std::to_string(lu.rank()) + " of " + std::to_string(nk_) +
           (nz_ > 0 ? "; the DAE has index > 1 there, or is underdetermined)" : ")");
  return "";
}

}  // namespace liftmpc
