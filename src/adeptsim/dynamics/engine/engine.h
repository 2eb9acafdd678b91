/* Shared declarations of the compiled engine adeptsim.dynamics._engine (module.c lists its files):
 * the link table and leg types, the size limits, the two small leg helpers (static inline: each
 * file that calls them inlines them), and the functions one file calls in another, hidden: the
 * module exports PyInit__engine only. */
#ifndef ADEPTSIM_ENGINE_H
#define ADEPTSIM_ENGINE_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ the closed-loop model */
#define MAXK 16
#define MAXNI (2 + 4 * MAXK)

typedef struct {
    int k, e0, s;
    double mass, length;
    const double *M0, *dM0, *tip, *phi;   /* (s,s), (k,s,s), (2,k), (2,k) row-major */
} Link;

typedef struct { double c1, s1, c2, s2, v1[2], v2[2], w[2]; } Leg;

/* Frame angles and tip vectors v = (l, 0) + Phi(1) q_e of both legs (q_e may be NULL). */
static inline void legs_of(const Link *L, const double *qa, const double *qe, const double *qp, Leg *G)
{
    for (int leg = 0; leg < 2; leg++) {
        const Link *P = &L[2 * leg], *D = &L[2 * leg + 1];
        Leg *g = &G[leg];
        g->c1 = cos(qa[leg]); g->s1 = sin(qa[leg]);
        g->c2 = cos(qp[2 + 3 * leg]); g->s2 = sin(qp[2 + 3 * leg]);
        g->v1[0] = P->length; g->v1[1] = 0.0;
        g->v2[0] = D->length; g->v2[1] = 0.0;
        if (qe) {
            for (int i = 0; i < P->k; i++) {
                g->v1[0] += P->tip[i] * qe[P->e0 + i];
                g->v1[1] += P->tip[P->k + i] * qe[P->e0 + i];
            }
            for (int i = 0; i < D->k; i++) {
                g->v2[0] += D->tip[i] * qe[D->e0 + i];
                g->v2[1] += D->tip[D->k + i] * qe[D->e0 + i];
            }
        }
        /* w = R2 S v2 */
        g->w[0] = -g->c2 * g->v2[1] - g->s2 * g->v2[0];
        g->w[1] = -g->s2 * g->v2[1] + g->c2 * g->v2[0];
    }
}

static inline int singular(const Leg *G, double tol)
{
    const double *w1 = G[0].w, *w2 = G[1].w;
    double cr = w1[0] * w2[1] - w1[1] * w2[0];
    double sm = fabs(cr) / (hypot(w1[0], w1[1]) * hypot(w2[0], w2[1]));
    return !(sm >= tol);
}

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* linalg.c */
int lu(double *A, int *piv, int m);
int chol(double *A, double *dinv, int m);
void chol_solve(const double *L, const double *dinv, double *b, int m);
void lu_solve(const double *A, const int *piv, double *b, int m);
int solve_sys(double *S, const double *S0, double *dinv, int *piv, double *r, int m, int sym);
int factor_sys(double *S, const double *S0, double *dinv, int *piv, int m, int sym);
void solve_fact(const double *S, const double *dinv, const int *piv, double *r, int m, int f);

/* geometry.c */
int parse_links(const long long *li, const double *ld, Py_ssize_t nld, Link *L, int ne);
void jacobian(const Link *L, const Leg *G, int ni, double *J);
void convective(const Link *L, const Leg *G, const double *qda, const double *qde, const double *qdp,
                double *gamma);
int close_rigid(const Link *L, double a, const double *qa, double *qp, double tol, int max_iter, double stol,
                Leg *G);

/* rigid.c */
void rigid_mc(const Link *L, int ni, double *Mc);
int rigid_one(const Link *L, int ni, double mt, double g0, double g1, int has_g, double tol,
              const double *Mc, const double *qa, const double *qda, const double *qp, const Leg *Gin,
              double *M, double *H, double *J, double *gam, double *qdp, double *A, double *B);

/* the module's functions (module.c): newmark.c, rigid.c, geometry.c, stepping.c */
PyObject *newmark(PyObject *self, PyObject *args);
PyObject *node_mv(PyObject *self, PyObject *args);
PyObject *rigid_terms(PyObject *self, PyObject *args);
PyObject *elastic_motion(PyObject *self, PyObject *args);
PyObject *direct_step(PyObject *self, PyObject *args);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
