// The compiled kernels must compute what the SUNDIALS reference kernels compute: each operation
// is compared with the library's own serial/dense implementation on the same data.
#include <gtest/gtest.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <random>
#include <vector>

#include "solvers/sundials_kernels.hpp"

namespace {

using namespace vdvp::solvers;

class Kernels : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_EQ(SUNContext_Create(nullptr, &ctx_), 0); }
  void TearDown() override {
    for (N_Vector v : vectors_) N_VDestroy(v);
    SUNContext_Free(&ctx_);
  }
  // A fast vector and a plain one holding the same random entries (never zero).
  std::pair<N_Vector, N_Vector> pair(int n) {
    N_Vector f = N_VNew_Serial(n, ctx_), r = N_VNew_Serial(n, ctx_);
    install_fast_vector_ops(f);
    for (int i = 0; i < n; ++i) {
      const double x =
          std::uniform_real_distribution<double>(0.1, 2.0)(rng_) * (rng_() % 2 ? 1 : -1);
      NV_Ith_S(f, i) = NV_Ith_S(r, i) = x;
    }
    vectors_.push_back(f);
    vectors_.push_back(r);
    return {f, r};
  }
  static void expect_same(N_Vector a, N_Vector b) {
    for (sunindextype i = 0; i < NV_LENGTH_S(a); ++i)
      EXPECT_DOUBLE_EQ(NV_Ith_S(a, i), NV_Ith_S(b, i)) << "entry " << i;
  }
  SUNContext ctx_ = nullptr;
  std::mt19937 rng_{42};
  std::vector<N_Vector> vectors_;
};

TEST_F(Kernels, ElementwiseOperationsMatchSerial) {
  const int n = 13;
  auto [x, xr] = pair(n);
  auto [y, yr] = pair(n);
  auto [z, zr] = pair(n);
  N_VLinearSum(0.7, x, -1.3, y, z);
  N_VLinearSum_Serial(0.7, xr, -1.3, yr, zr);
  expect_same(z, zr);
  N_VLinearSum(2.0, z, 1.0, y, z);  // aliased output
  N_VLinearSum_Serial(2.0, zr, 1.0, yr, zr);
  expect_same(z, zr);
  N_VProd(x, y, z), N_VProd_Serial(xr, yr, zr), expect_same(z, zr);
  N_VDiv(x, y, z), N_VDiv_Serial(xr, yr, zr), expect_same(z, zr);
  N_VScale(-3.5, x, z), N_VScale_Serial(-3.5, xr, zr), expect_same(z, zr);
  N_VAbs(x, z), N_VAbs_Serial(xr, zr), expect_same(z, zr);
  N_VInv(x, z), N_VInv_Serial(xr, zr), expect_same(z, zr);
  N_VAddConst(x, 0.25, z), N_VAddConst_Serial(xr, 0.25, zr), expect_same(z, zr);
  N_VCompare(1.0, x, z), N_VCompare_Serial(1.0, xr, zr), expect_same(z, zr);
  N_VConst(4.0, z), N_VConst_Serial(4.0, zr), expect_same(z, zr);
  EXPECT_TRUE(N_VInvTest(x, z));
  NV_Ith_S(x, 3) = 0.0;
  EXPECT_FALSE(N_VInvTest(x, z));
}

TEST_F(Kernels, ReductionsMatchSerial) {
  const int n = 16;
  auto [x, xr] = pair(n);
  auto [w, wr] = pair(n);
  EXPECT_NEAR(N_VWrmsNorm(x, w), N_VWrmsNorm_Serial(xr, wr), 1e-15);
  EXPECT_NEAR(N_VWL2Norm(x, w), N_VWL2Norm_Serial(xr, wr), 1e-14);
  EXPECT_NEAR(N_VDotProd(x, w), N_VDotProd_Serial(xr, wr), 1e-14);
  EXPECT_EQ(N_VMaxNorm(x), N_VMaxNorm_Serial(xr));
  EXPECT_EQ(N_VMin(x), N_VMin_Serial(xr));
  EXPECT_NEAR(N_VL1Norm(x), N_VL1Norm_Serial(xr), 1e-14);
}

TEST_F(Kernels, FusedAndArrayOperationsMatchSerial) {
  const int n = 9;
  auto [a, ar] = pair(n);
  auto [b, br] = pair(n);
  auto [c, cr] = pair(n);
  auto [z, zr] = pair(n);
  double coef[3] = {0.5, -2.0, 1.25};
  N_Vector X[3] = {a, b, c}, Xr[3] = {ar, br, cr};
  N_VLinearCombination(3, coef, X, z);
  N_VLinearCombination_Serial(3, coef, Xr, zr);
  expect_same(z, zr);
  N_VLinearCombination(3, coef, X, a);  // output aliases X[0], as CVODE uses it
  N_VLinearCombination_Serial(3, coef, Xr, ar);
  expect_same(a, ar);
  N_Vector Y[2] = {b, c}, Yr[2] = {br, cr};
  N_VScaleAddMulti(2, coef, z, Y, Y);
  N_VScaleAddMulti_Serial(2, coef, zr, Yr, Yr);
  expect_same(b, br);
  expect_same(c, cr);
  N_VScaleVectorArray(2, coef, Y, Y);
  N_VScaleVectorArray_Serial(2, coef, Yr, Yr);
  expect_same(b, br);
  expect_same(c, cr);
  double m[2], mr[2];
  N_VWrmsNormVectorArray(2, Y, Y, m);
  N_VWrmsNormVectorArray_Serial(2, Yr, Yr, mr);
  EXPECT_NEAR(m[0], mr[0], 1e-14);
  EXPECT_NEAR(m[1], mr[1], 1e-14);
  // Clones (CVODE's work vectors) carry the fast table.
  N_Vector k = N_VClone(a);
  EXPECT_EQ(k->ops->nvlinearsum, a->ops->nvlinearsum);
  N_VDestroy(k);
}

TEST_F(Kernels, DenseLuSolvesLikeSundials) {
  const int n = 12;
  SUNMatrix A = SUNDenseMatrix(n, n, ctx_), Ar = SUNDenseMatrix(n, n, ctx_);
  install_fast_matrix_ops(A);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) SM_ELEMENT_D(A, i, j) = SM_ELEMENT_D(Ar, i, j) = u(rng_);
  SUNMatScaleAddI(-3.0, A);  // I - 3 A, the Newton matrix shape
  SUNMatScaleAddI_Dense(-3.0, Ar);
  for (int k = 0; k < n * n; ++k) EXPECT_DOUBLE_EQ(SM_DATA_D(A)[k], SM_DATA_D(Ar)[k]);
  // Small diagonal entries (one exactly zero) force row interchanges at most steps.
  for (int k = 0; k < n; ++k)
    SM_ELEMENT_D(A, k, k) = SM_ELEMENT_D(Ar, k, k) = k == 0 ? 0.0 : 1e-3 * u(rng_);
  SUNMatrix B = SUNMatClone(A);
  EXPECT_EQ(B->ops->copy, A->ops->copy);
  SUNMatCopy(A, B);
  auto [b, br] = pair(n);
  auto [x, xr] = pair(n);
  SUNLinearSolver fast = make_dense_lu_solver(x, A, ctx_);
  SUNLinearSolver ref = SUNLinSol_Dense(xr, Ar, ctx_);
  ASSERT_NE(fast, nullptr);
  ASSERT_EQ(SUNLinSolInitialize(fast), 0);
  ASSERT_EQ(SUNLinSolInitialize(ref), 0);
  ASSERT_EQ(SUNLinSolSetup(fast, A), 0);
  ASSERT_EQ(SUNLinSolSetup(ref, Ar), 0);
  ASSERT_EQ(SUNLinSolSolve(fast, A, x, b, 0.0), 0);
  ASSERT_EQ(SUNLinSolSolve(ref, Ar, xr, br, 0.0), 0);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(NV_Ith_S(x, i), NV_Ith_S(xr, i), 1e-12);
  // The residual of the original system, B x - b, vanishes.
  for (int i = 0; i < n; ++i) {
    double r = -NV_Ith_S(b, i);
    for (int j = 0; j < n; ++j) r += SM_ELEMENT_D(B, i, j) * NV_Ith_S(x, j);
    EXPECT_NEAR(r, 0.0, 1e-12);
  }
  // A singular matrix is a recoverable (positive) failure naming the column.
  SUNMatZero(A);
  EXPECT_GT(SUNLinSolSetup(fast, A), 0);
  EXPECT_EQ(SUNLinSolLastFlag(fast), 1);
  SUNLinSolFree(fast);
  SUNLinSolFree(ref);
  SUNMatDestroy(A);
  SUNMatDestroy(Ar);
  SUNMatDestroy(B);
}

}  // namespace
