#include "solvers/sundials_kernels.hpp"

#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <new>
#include <vector>

namespace vdvp::solvers {
namespace {

using Real = realtype;
using Index = sunindextype;

inline Real* data(N_Vector v) { return NV_DATA_S(v); }
inline Index length(N_Vector v) { return NV_LENGTH_S(v); }

// Element-wise loops may alias (z == x or z == y), so each element is read before it is written.
void linear_sum(Real a, N_Vector x, Real b, N_Vector y, N_Vector z) {
  const Real *xd = data(x), *yd = data(y);
  Real* zd = data(z);
  const Index n = length(x);
  for (Index i = 0; i < n; ++i) zd[i] = a * xd[i] + b * yd[i];
}

void constant(Real c, N_Vector z) { std::fill_n(data(z), length(z), c); }

void prod(N_Vector x, N_Vector y, N_Vector z) {
  const Real *xd = data(x), *yd = data(y);
  Real* zd = data(z);
  for (Index i = 0, n = length(x); i < n; ++i) zd[i] = xd[i] * yd[i];
}

void div(N_Vector x, N_Vector y, N_Vector z) {
  const Real *xd = data(x), *yd = data(y);
  Real* zd = data(z);
  for (Index i = 0, n = length(x); i < n; ++i) zd[i] = xd[i] / yd[i];
}

void scale(Real c, N_Vector x, N_Vector z) {
  const Real* xd = data(x);
  Real* zd = data(z);
  for (Index i = 0, n = length(x); i < n; ++i) zd[i] = c * xd[i];
}

void abs_value(N_Vector x, N_Vector z) {
  const Real* xd = data(x);
  Real* zd = data(z);
  for (Index i = 0, n = length(x); i < n; ++i) zd[i] = std::abs(xd[i]);
}

void inv(N_Vector x, N_Vector z) {
  const Real* xd = data(x);
  Real* zd = data(z);
  for (Index i = 0, n = length(x); i < n; ++i) zd[i] = 1.0 / xd[i];
}

void add_const(N_Vector x, Real b, N_Vector z) {
  const Real* xd = data(x);
  Real* zd = data(z);
  for (Index i = 0, n = length(x); i < n; ++i) zd[i] = xd[i] + b;
}

Real dot(N_Vector x, N_Vector y) {
  const Real *xd = data(x), *yd = data(y);
  Real s = 0;
  for (Index i = 0, n = length(x); i < n; ++i) s += xd[i] * yd[i];
  return s;
}

Real max_norm(N_Vector x) {
  const Real* xd = data(x);
  Real m = 0;
  for (Index i = 0, n = length(x); i < n; ++i) m = std::max(m, std::abs(xd[i]));
  return m;
}

Real wsqr_sum(N_Vector x, N_Vector w) {
  const Real *xd = data(x), *wd = data(w);
  Real s = 0;
  for (Index i = 0, n = length(x); i < n; ++i) {
    const Real p = xd[i] * wd[i];
    s += p * p;
  }
  return s;
}

Real wrms_norm(N_Vector x, N_Vector w) {
  return std::sqrt(wsqr_sum(x, w) / static_cast<Real>(length(x)));
}

Real wl2_norm(N_Vector x, N_Vector w) { return std::sqrt(wsqr_sum(x, w)); }

Real min_value(N_Vector x) {
  const Real* xd = data(x);
  Real m = xd[0];
  for (Index i = 1, n = length(x); i < n; ++i) m = std::min(m, xd[i]);
  return m;
}

Real l1_norm(N_Vector x) {
  const Real* xd = data(x);
  Real s = 0;
  for (Index i = 0, n = length(x); i < n; ++i) s += std::abs(xd[i]);
  return s;
}

void compare(Real c, N_Vector x, N_Vector z) {
  const Real* xd = data(x);
  Real* zd = data(z);
  for (Index i = 0, n = length(x); i < n; ++i) zd[i] = std::abs(xd[i]) >= c ? 1.0 : 0.0;
}

booleantype inv_test(N_Vector x, N_Vector z) {
  const Real* xd = data(x);
  Real* zd = data(z);
  booleantype ok = SUNTRUE;
  for (Index i = 0, n = length(x); i < n; ++i) {
    if (xd[i] == 0.0) {
      ok = SUNFALSE;
    } else {
      zd[i] = 1.0 / xd[i];
    }
  }
  return ok;
}

// z = sum_i c[i] X[i]; z may be X[0].
int linear_combination(int nv, Real* c, N_Vector* X, N_Vector z) {
  Real* zd = data(z);
  const Index n = length(z);
  for (Index j = 0; j < n; ++j) {
    Real s = 0;
    for (int i = 0; i < nv; ++i) s += c[i] * data(X[i])[j];
    zd[j] = s;
  }
  return 0;
}

// Z[i] = a[i] x + Y[i]; Z[i] may be Y[i].
int scale_add_multi(int nv, Real* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  const Real* xd = data(x);
  const Index n = length(x);
  for (int i = 0; i < nv; ++i) {
    const Real* yd = data(Y[i]);
    Real* zd = data(Z[i]);
    for (Index j = 0; j < n; ++j) zd[j] = a[i] * xd[j] + yd[j];
  }
  return 0;
}

int dot_prod_multi(int nv, N_Vector x, N_Vector* Y, Real* d) {
  for (int i = 0; i < nv; ++i) d[i] = dot(x, Y[i]);
  return 0;
}

int linear_sum_array(int nv, Real a, N_Vector* X, Real b, N_Vector* Y, N_Vector* Z) {
  for (int i = 0; i < nv; ++i) linear_sum(a, X[i], b, Y[i], Z[i]);
  return 0;
}

int scale_array(int nv, Real* c, N_Vector* X, N_Vector* Z) {
  for (int i = 0; i < nv; ++i) scale(c[i], X[i], Z[i]);
  return 0;
}

int const_array(int nv, Real c, N_Vector* Z) {
  for (int i = 0; i < nv; ++i) constant(c, Z[i]);
  return 0;
}

int wrms_norm_array(int nv, N_Vector* X, N_Vector* W, Real* m) {
  for (int i = 0; i < nv; ++i) m[i] = wrms_norm(X[i], W[i]);
  return 0;
}

// --- dense matrix -------------------------------------------------------------------------

int mat_zero(SUNMatrix A) {
  std::fill_n(SM_DATA_D(A), SM_LDATA_D(A), 0.0);
  return 0;
}

int mat_copy(SUNMatrix A, SUNMatrix B) {  // B = A
  std::copy_n(SM_DATA_D(A), SM_LDATA_D(A), SM_DATA_D(B));
  return 0;
}

int mat_scale_add_identity(Real c, SUNMatrix A) {  // A = c A + I
  Real* a = SM_DATA_D(A);
  const Index rows = SM_ROWS_D(A), cols = SM_COLUMNS_D(A);
  for (Index k = 0, n = rows * cols; k < n; ++k) a[k] *= c;
  for (Index j = 0; j < std::min(rows, cols); ++j) a[j * rows + j] += 1.0;
  return 0;
}

SUNMatrix mat_clone(SUNMatrix A) {
  SUNMatrix B = SUNDenseMatrix(SM_ROWS_D(A), SM_COLUMNS_D(A), A->sunctx);
  if (B != nullptr) *B->ops = *A->ops;
  return B;
}

// --- dense LU -------------------------------------------------------------------------------

struct LuContent {
  std::vector<Index> pivots;
  std::vector<Real> inv_diag;  // 1/U(k,k): the solve multiplies instead of dividing
  sunindextype last_flag = 0;
};

LuContent& lu(SUNLinearSolver S) { return *static_cast<LuContent*>(S->content); }

SUNLinearSolver_Type lu_type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID lu_id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
int lu_initialize(SUNLinearSolver S) {
  lu(S).last_flag = 0;
  return SUNLS_SUCCESS;
}

// Column-major Doolittle with partial pivoting; L (unit diagonal) and U overwrite A.
int lu_setup(SUNLinearSolver S, SUNMatrix A) {
  LuContent& c = lu(S);
  const Index n = SM_ROWS_D(A);
  Real* a = SM_DATA_D(A);
  c.pivots.resize(n);
  c.inv_diag.resize(n);
  for (Index k = 0; k < n; ++k) {
    Real* col_k = a + k * n;
    Index p = k;
    Real best = std::abs(col_k[k]);
    for (Index i = k + 1; i < n; ++i)
      if (std::abs(col_k[i]) > best) best = std::abs(col_k[i]), p = i;
    c.pivots[k] = p;
    if (best == 0.0) {
      c.last_flag = k + 1;
      return SUNLS_LUFACT_FAIL;  // positive: recoverable
    }
    if (p != k)
      for (Index j = 0; j < n; ++j) std::swap(a[j * n + k], a[j * n + p]);
    const Real inv_pivot = 1.0 / col_k[k];
    c.inv_diag[k] = inv_pivot;
    for (Index i = k + 1; i < n; ++i) col_k[i] *= inv_pivot;
    for (Index j = k + 1; j < n; ++j) {
      Real* col_j = a + j * n;
      const Real f = col_j[k];
      if (f == 0.0) continue;
      for (Index i = k + 1; i < n; ++i) col_j[i] -= f * col_k[i];
    }
  }
  c.last_flag = 0;
  return SUNLS_SUCCESS;
}

int lu_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, Real) {
  const LuContent& c = lu(S);
  const Index n = SM_ROWS_D(A);
  const Real* a = SM_DATA_D(A);
  Real* xd = data(x);
  if (x != b) std::copy_n(data(b), n, xd);
  // The factorisation swapped whole rows (L included), so the right-hand side takes every
  // interchange before the forward substitution, as LAPACK's getrs does.
  for (Index k = 0; k < n; ++k) {
    const Index p = c.pivots[k];
    if (p != k) std::swap(xd[k], xd[p]);
  }
  for (Index k = 0; k < n; ++k) {
    const Real xk = xd[k];
    const Real* l = a + k * n;
    for (Index i = k + 1; i < n; ++i) xd[i] -= l[i] * xk;
  }
  for (Index k = n - 1; k >= 0; --k) {
    const Real xk = xd[k] * c.inv_diag[k];
    xd[k] = xk;
    const Real* u = a + k * n;
    for (Index i = 0; i < k; ++i) xd[i] -= u[i] * xk;
  }
  return SUNLS_SUCCESS;
}

sunindextype lu_last_flag(SUNLinearSolver S) { return lu(S).last_flag; }

int lu_free(SUNLinearSolver S) {
  if (S == nullptr) return SUNLS_SUCCESS;
  delete static_cast<LuContent*>(S->content);
  S->content = nullptr;
  SUNLinSolFreeEmpty(S);
  return SUNLS_SUCCESS;
}

}  // namespace

void install_fast_vector_ops(N_Vector v) {
  N_Vector_Ops o = v->ops;
  o->nvlinearsum = linear_sum;
  o->nvconst = constant;
  o->nvprod = prod;
  o->nvdiv = div;
  o->nvscale = scale;
  o->nvabs = abs_value;
  o->nvinv = inv;
  o->nvaddconst = add_const;
  o->nvdotprod = dot;
  o->nvmaxnorm = max_norm;
  o->nvwrmsnorm = wrms_norm;
  o->nvmin = min_value;
  o->nvwl2norm = wl2_norm;
  o->nvl1norm = l1_norm;
  o->nvcompare = compare;
  o->nvinvtest = inv_test;
  o->nvlinearcombination = linear_combination;
  o->nvscaleaddmulti = scale_add_multi;
  o->nvdotprodmulti = dot_prod_multi;
  o->nvlinearsumvectorarray = linear_sum_array;
  o->nvscalevectorarray = scale_array;
  o->nvconstvectorarray = const_array;
  o->nvwrmsnormvectorarray = wrms_norm_array;
  // Sensitivity-only array operations fall back to SUNDIALS' loops over the operations above.
  o->nvscaleaddmultivectorarray = nullptr;
  o->nvlinearcombinationvectorarray = nullptr;
  o->nvdotprodlocal = dot;
  o->nvmaxnormlocal = max_norm;
  o->nvminlocal = min_value;
  o->nvl1normlocal = l1_norm;
  o->nvinvtestlocal = inv_test;
  o->nvwsqrsumlocal = wsqr_sum;
}

void install_fast_matrix_ops(SUNMatrix A) {
  A->ops->zero = mat_zero;
  A->ops->copy = mat_copy;
  A->ops->scaleaddi = mat_scale_add_identity;
  A->ops->clone = mat_clone;
}

SUNLinearSolver make_dense_lu_solver(N_Vector y, SUNMatrix A, SUNContext ctx) {
  if (SUNMatGetID(A) != SUNMATRIX_DENSE || SM_ROWS_D(A) != SM_COLUMNS_D(A) ||
      SM_ROWS_D(A) != length(y))
    return nullptr;
  SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
  if (S == nullptr) return nullptr;
  S->ops->gettype = lu_type;
  S->ops->getid = lu_id;
  S->ops->initialize = lu_initialize;
  S->ops->setup = lu_setup;
  S->ops->solve = lu_solve;
  S->ops->lastflag = lu_last_flag;
  S->ops->free = lu_free;
  S->content = new (std::nothrow) LuContent;
  if (S->content == nullptr) {
    SUNLinSolFreeEmpty(S);
    return nullptr;
  }
  lu(S).pivots.resize(length(y));
  return S;
}

}  // namespace vdvp::solvers
