/* Dense linear algebra of the engine: LU with partial pivoting and Cholesky factors of small
 * m x m row-major matrices, their solves, and the factor-or-fall-back-to-LU helpers of direct_step. */
#include "engine.h"

/* LU with partial pivoting of the m x m row-major matrix A, in place; returns 0 or -1 if singular. */
int lu(double *A, int *piv, int m)
{
    for (int j = 0; j < m; j++) {
        int p = j;
        double best = fabs(A[j * m + j]);
        for (int i = j + 1; i < m; i++) {
            double v = fabs(A[i * m + j]);
            if (v > best) { best = v; p = i; }
        }
        if (!(best > 0.0) || !isfinite(best)) return -1;
        piv[j] = p;
        if (p != j) {
            for (int c = 0; c < m; c++) {
                double t = A[j * m + c]; A[j * m + c] = A[p * m + c]; A[p * m + c] = t;
            }
        }
        double d = A[j * m + j];
        for (int i = j + 1; i < m; i++) {
            double l = A[i * m + j] / d;
            A[i * m + j] = l;
            if (l != 0.0) {
                for (int c = j + 1; c < m; c++) A[i * m + c] -= l * A[j * m + c];
            }
        }
    }
    return 0;
}

/* Cholesky factor (lower, in place) of the symmetric matrix A, with the reciprocals of its
 * diagonal in dinv (m); 0 or -1 if not positive definite. */
int chol(double *A, double *dinv, int m)
{
    for (int j = 0; j < m; j++) {
        double d = A[j * m + j];
        for (int k = 0; k < j; k++) d -= A[j * m + k] * A[j * m + k];
        if (!(d > 0.0) || !isfinite(d)) return -1;
        d = sqrt(d);
        const double di = 1.0 / d;
        A[j * m + j] = d;
        dinv[j] = di;
        for (int i = j + 1; i < m; i++) {
            double v = A[i * m + j];
            for (int k = 0; k < j; k++) v -= A[i * m + k] * A[j * m + k];
            A[i * m + j] = v * di;
        }
    }
    return 0;
}

void chol_solve(const double *L, const double *dinv, double *b, int m)
{
    for (int i = 0; i < m; i++) {
        double v = b[i];
        for (int k = 0; k < i; k++) v -= L[i * m + k] * b[k];
        b[i] = v * dinv[i];
    }
    for (int i = m - 1; i >= 0; i--) {
        double v = b[i];
        for (int k = i + 1; k < m; k++) v -= L[k * m + i] * b[k];
        b[i] = v * dinv[i];
    }
}

void lu_solve(const double *A, const int *piv, double *b, int m)
{
    for (int j = 0; j < m; j++) {
        int p = piv[j];
        if (p != j) { double t = b[j]; b[j] = b[p]; b[p] = t; }
    }
    for (int i = 0; i < m; i++) {
        double s = b[i];
        for (int k = 0; k < i; k++) s -= A[i * m + k] * b[k];
        b[i] = s;
    }
    for (int i = m - 1; i >= 0; i--) {
        double s = b[i];
        for (int k = i + 1; k < m; k++) s -= A[i * m + k] * b[k];
        b[i] = s / A[i * m + i];
    }
}

/* Solve S y = r in place (S overwritten): Cholesky if sym and positive definite, else LU (S0 the
 * matrix again for the LU).  0 or -1 (singular). */
int solve_sys(double *S, const double *S0, double *dinv, int *piv, double *r, int m, int sym)
{
    if (sym && chol(S, dinv, m) == 0) { chol_solve(S, dinv, r, m); return 0; }
    memcpy(S, S0, sizeof(double) * (size_t)m * m);
    if (lu(S, piv, m) != 0) return -1;
    lu_solve(S, piv, r, m);
    return 0;
}

/* Factor S (S0 its copy) by Cholesky if sym and positive definite (1), else LU (2); -1 singular. */
int factor_sys(double *S, const double *S0, double *dinv, int *piv, int m, int sym)
{
    if (sym && chol(S, dinv, m) == 0) return 1;
    memcpy(S, S0, sizeof(double) * (size_t)m * m);
    return lu(S, piv, m) == 0 ? 2 : -1;
}

void solve_fact(const double *S, const double *dinv, const int *piv, double *r, int m, int f)
{
    if (f == 1) chol_solve(S, dinv, r, m); else lu_solve(S, piv, r, m);
}
