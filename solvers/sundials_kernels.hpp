#pragma once
// Compiled replacements for the SUNDIALS serial vector, dense matrix and dense linear-solver
// kernels. Debian 12 ships SUNDIALS 6.4.1 built without optimisation (its kernels keep every
// intermediate on the stack), and for our 9..13-state systems those kernels were ~40 % of a
// full-model step. SUNDIALS dispatches every operation through a per-object table of function
// pointers, so these are installed through its public API: CVODE's own logic is untouched.
#include <nvector/nvector_serial.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

namespace vdvp::solvers {

// Replaces the arithmetic and reduction operations of a serial N_Vector. Clones inherit them,
// so installing them on the vectors handed to CVODE covers all of its internal work vectors.
void install_fast_vector_ops(N_Vector v);

// Replaces zero, copy, scale-add-identity and clone of a SUNDenseMatrix (clones keep them).
void install_fast_matrix_ops(SUNMatrix dense);

// LU with partial pivoting, in place in the dense matrix, as SUNLinSol_Dense does; a zero pivot
// is a recoverable failure (CVODE retries with a smaller step).
SUNLinearSolver make_dense_lu_solver(N_Vector y, SUNMatrix dense, SUNContext ctx);

}  // namespace vdvp::solvers
