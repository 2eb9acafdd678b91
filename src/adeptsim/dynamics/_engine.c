/* The compiled parts of adeptsim's simulation engine (see README, "Why a C extension").
 *
 * 1. newmark: Newmark's recurrence for linear time-varying systems, M(t) x'' + C x' + K x = f(t).
 * 2. rigid_terms: the reduced model M*, H* of eqs. 2.44-2.45 along a rigid motion (q_e = 0,
 *    qd_e = 0), the coefficients of the linearised inverse dynamic model.
 * 3. elastic_motion: the end-effector motion of the deformed mechanism (loop closure by Newton,
 *    velocity and acceleration by eqs. 2.96-2.97).
 * 4. node_mv: per-node products M[idx[k]] x[k] + H[idx[k]] (forcing and torques of eqs. 2.49-2.50).
 * 5. direct_step: the direct model (eq. 2.46) stepped by implicit Newmark with a sampled joint controller.
 * 2 and 3 are a second implementation of adeptsim.dynamics.closed_loop (numpy), which stays
 * the reference: tests/test_dynamics.py compares the two.  Plain C with the buffer protocol.
 *
 * 1. The sequential part of adeptsim.dynamics.integrators.newmark_ltv: everything that can be
 * batched over the time nodes is done in numpy; what remains is a recurrence whose step k+1
 * needs step k, which numpy cannot vectorise.  Per step (Newmark, parameters beta, gamma):
 *
 *   xp = x + h v + h^2 (1/2 - beta) a,   vp = v + h (1 - gamma) a
 *   (M_k+1 + gamma h C + beta h^2 K) a_k+1 = f_k+1 - C vp - K xp
 *   x_k+1 = xp + beta h^2 a_k+1,          v_k+1 = vp + gamma h a_k+1
 *
 * solved by LU with partial pivoting (the matrices need not be symmetric); the factors are
 * reused while the effective matrix stays the same (the hold window).  M_k is row idx[k] of
 * the table M, so that nodes of one configuration share one matrix.  A step of length h = 0
 * leaves x, v unchanged and recomputes a from the equation (a jump of the forcing).
 * Plain C with the Python buffer protocol only (no numpy headers).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* LU with partial pivoting of the m x m row-major matrix A, in place; returns 0 or -1 if singular. */
static int lu(double *A, int *piv, int m)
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
static int chol(double *A, double *dinv, int m)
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

static void chol_solve(const double *L, const double *dinv, double *b, int m)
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

static void lu_solve(const double *A, const int *piv, double *b, int m)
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

/* newmark(h, idx, M, K, C, f, z, m, k_varies, c_varies, beta, gamma, flags, ld, off) -> index of a singular step or -1
 * flags: 1 = the matrices are symmetric (Cholesky, else LU), 2 = C is zero (skipped).
 * M rows are (ld, ld) matrices whose block [off, off + m) is the mass matrix (ld = m, off = 0: M itself).
 * h (n-1,), idx (n,) int64 rows of M, M (u, m, m), K (m, m) or (n, m, m), C likewise, f (n, m):
 * float64 (idx int64), C-contiguous.
 * z (n, 3m) writable: row 0 holds (x0, v0, a0) on entry; rows 1..n-1 are filled. */
static PyObject *newmark(PyObject *self, PyObject *args)
{
    Py_buffer hb, ib, Mb, Kb, Cb, fb, zb;
    int m, kv, cv, flags, ld, off;
    double beta, gamma;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*w*iiiddiii", &hb, &ib, &Mb, &Kb, &Cb, &fb, &zb, &m, &kv, &cv, &beta, &gamma,
                          &flags, &ld, &off))
        return NULL;
    Py_ssize_t n = hb.len / (Py_ssize_t)sizeof(double) + 1;
    const double *h = hb.buf, *M = Mb.buf, *K = Kb.buf, *C = Cb.buf, *f = fb.buf;
    const long long *idx = ib.buf;
    if (ld < m || off < 0 || off + m > ld) ld = -1;
    Py_ssize_t nrow = ld > 0 ? Mb.len / ((Py_ssize_t)sizeof(double) * (Py_ssize_t)ld * ld) : 0;
    double *z = zb.buf;
    Py_ssize_t mm = (Py_ssize_t)m * m;
    long bad = -1;
    int idx_ok = ib.len >= (Py_ssize_t)sizeof(long long) * n;
    for (Py_ssize_t k = 0; idx_ok && k < n; k++) idx_ok = idx[k] >= 0 && idx[k] < nrow;
    if (m <= 0 || ld <= 0 || !idx_ok || fb.len < (Py_ssize_t)sizeof(double) * n * m ||
        zb.len < (Py_ssize_t)sizeof(double) * n * 3 * m || Kb.len < (Py_ssize_t)sizeof(double) * (kv ? n : 1) * mm ||
        Cb.len < (Py_ssize_t)sizeof(double) * (cv ? n : 1) * mm) {
        PyBuffer_Release(&hb); PyBuffer_Release(&ib); PyBuffer_Release(&Mb); PyBuffer_Release(&Kb);
        PyBuffer_Release(&Cb); PyBuffer_Release(&fb); PyBuffer_Release(&zb);
        PyErr_SetString(PyExc_ValueError, "newmark: buffer sizes do not match");
        return NULL;
    }
    double *S = malloc(sizeof(double) * mm);
    double *xp = malloc(sizeof(double) * m), *vp = malloc(sizeof(double) * m), *r = malloc(sizeof(double) * m);
    double *dinv = malloc(sizeof(double) * m);
    int *piv = malloc(sizeof(int) * m);
    if (!S || !xp || !vp || !r || !piv || !dinv) {
        free(S); free(xp); free(vp); free(r); free(piv); free(dinv);
        PyBuffer_Release(&hb); PyBuffer_Release(&ib); PyBuffer_Release(&Mb); PyBuffer_Release(&Kb);
        PyBuffer_Release(&Cb); PyBuffer_Release(&fb); PyBuffer_Release(&zb);
        return PyErr_NoMemory();
    }
    long long last_row = -1;
    double last_h = -1.0;
    const int sym = flags & 1, czero = (flags & 2) != 0;
    int use_chol = 0;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k + 1 < n; k++) {
        const double hk = h[k];
        const double cx = beta * hk * hk, cvv = gamma * hk;
        const double *x = z + k * 3 * m, *v = x + m, *a = v + m;
        double *x1 = z + (k + 1) * 3 * m, *v1 = x1 + m, *a1 = v1 + m;
        const long long row = idx[k + 1];
        const double *Mk = M + row * (Py_ssize_t)ld * ld + (Py_ssize_t)off * ld + off;
        const int reuse = (row == last_row && hk == last_h && !kv && !cv);
        const double *Kk = K + (kv ? (k + 1) * mm : 0);
        const double *Ck = C + (cv ? (k + 1) * mm : 0);
        for (int i = 0; i < m; i++) {
            xp[i] = x[i] + hk * v[i] + hk * hk * (0.5 - beta) * a[i];
            vp[i] = v[i] + hk * (1.0 - gamma) * a[i];
        }
        for (int i = 0; i < m; i++) {
            double s = f[(k + 1) * m + i];
            const double *Ki = Kk + i * m;
            for (int j = 0; j < m; j++) s -= Ki[j] * xp[j];
            if (!czero) {
                const double *Ci = Ck + i * m;
                for (int j = 0; j < m; j++) s -= Ci[j] * vp[j];
            }
            r[i] = s;
        }
        if (!reuse) {
            if (czero)
                for (int i = 0; i < m; i++)
                    for (int j = 0; j < m; j++) S[i * m + j] = Mk[i * ld + j] + cx * Kk[i * m + j];
            else
                for (int i = 0; i < m; i++)
                    for (int j = 0; j < m; j++) S[i * m + j] = Mk[i * ld + j] + cvv * Ck[i * m + j] + cx * Kk[i * m + j];
            use_chol = sym && chol(S, dinv, m) == 0;
            if (!use_chol) {
                for (int i = 0; i < m; i++)
                    for (int j = 0; j < m; j++) S[i * m + j] = Mk[i * ld + j] + cvv * Ck[i * m + j] + cx * Kk[i * m + j];
                if (lu(S, piv, m) != 0) { bad = (long)(k + 1); break; }
            }
            last_row = row;
            last_h = hk;
        }
        if (use_chol) chol_solve(S, dinv, r, m); else lu_solve(S, piv, r, m);
        for (int i = 0; i < m; i++) {
            a1[i] = r[i];
            x1[i] = xp[i] + cx * r[i];
            v1[i] = vp[i] + cvv * r[i];
        }
    }
    Py_END_ALLOW_THREADS
    free(S); free(xp); free(vp); free(r); free(piv); free(dinv);
    PyBuffer_Release(&hb); PyBuffer_Release(&ib); PyBuffer_Release(&Mb); PyBuffer_Release(&Kb);
    PyBuffer_Release(&Cb); PyBuffer_Release(&fb); PyBuffer_Release(&zb);
    return PyLong_FromLong(bad);
}


/* ------------------------------------------------------------------ the closed-loop model */
#define MAXK 16
#define MAXNI (2 + 4 * MAXK)

typedef struct {
    int k, e0, s;
    double mass, length;
    const double *M0, *dM0, *tip, *phi;   /* (s,s), (k,s,s), (2,k), (2,k) row-major */
} Link;

/* Link table: li (4, 2) int64 = (k, first elastic coordinate); ld = per link, in the order
 * 11, 12, 21, 22: mass, length, M0 (s*s), dM0 (k*s*s), tip (2*k), phi_int (2*k). */
static int parse_links(const long long *li, const double *ld, Py_ssize_t nld, Link *L, int ne)
{
    Py_ssize_t off = 0;
    for (int j = 0; j < 4; j++) {
        int k = (int)li[2 * j], e0 = (int)li[2 * j + 1], s = 3 + k;
        if (k < 0 || k > MAXK || e0 < 0 || e0 + k > ne) return -1;
        Py_ssize_t need = 2 + (Py_ssize_t)s * s + (Py_ssize_t)k * s * s + 4 * (Py_ssize_t)k;
        if (off + need > nld) return -1;
        L[j].k = k; L[j].e0 = e0; L[j].s = s;
        L[j].mass = ld[off]; L[j].length = ld[off + 1];
        L[j].M0 = ld + off + 2;
        L[j].dM0 = L[j].M0 + s * s;
        L[j].tip = L[j].dM0 + (Py_ssize_t)k * s * s;
        L[j].phi = L[j].tip + 2 * k;
        off += need;
    }
    return 0;
}

/* z = A^-1 r for the structured closure matrix of the columns w1, w2 (closed_loop.py). */
static void closure_solve(const double *w1, const double *w2, const double *r, double *z)
{
    double b1x = r[2] + r[0], b1y = r[3] + r[1];
    double dx = r[6] + r[4] - b1x, dy = r[7] + r[5] - b1y;
    double den = w2[0] * w1[1] - w1[0] * w2[1];
    double al = (w2[0] * dy - w2[1] * dx) / den;
    double be = (w1[0] * dy - w1[1] * dx) / den;
    z[0] = r[0]; z[1] = r[1]; z[3] = r[4]; z[4] = r[5];
    z[2] = al; z[5] = be;
    z[6] = b1x + w1[0] * al; z[7] = b1y + w1[1] * al;
}

typedef struct { double c1, s1, c2, s2, v1[2], v2[2], w[2]; } Leg;

/* Frame angles and tip vectors v = (l, 0) + Phi(1) q_e of both legs (q_e may be NULL). */
static void legs_of(const Link *L, const double *qa, const double *qe, const double *qp, Leg *G)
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

static int singular(const Leg *G, double tol)
{
    const double *w1 = G[0].w, *w2 = G[1].w;
    double cr = w1[0] * w2[1] - w1[1] * w2[0];
    double sm = fabs(cr) / (hypot(w1[0], w1[1]) * hypot(w2[0], w2[1]));
    return !(sm >= tol);
}

/* J = -A^-1 [C B] (8 x ni, row-major), eq. 2.92. */
static void jacobian(const Link *L, const Leg *G, int ni, double *J)
{
    double col[8], z[8];
    for (int c = 0; c < ni; c++) {
        for (int r = 0; r < 8; r++) col[r] = 0.0;
        for (int leg = 0; leg < 2; leg++) {
            const Leg *g = &G[leg];
            const Link *P = &L[2 * leg], *D = &L[2 * leg + 1];
            int r0 = 4 * leg, r1 = r0 + 2;
            if (c == leg) {   /* -R1 S v1 */
                col[r0] = g->c1 * g->v1[1] + g->s1 * g->v1[0];
                col[r0 + 1] = g->s1 * g->v1[1] - g->c1 * g->v1[0];
            }
            int ip = c - 2 - P->e0, id = c - 2 - D->e0;
            if (ip >= 0 && ip < P->k) {   /* -R1 tip */
                double tx = P->tip[ip], ty = P->tip[P->k + ip];
                col[r0] = -(g->c1 * tx - g->s1 * ty);
                col[r0 + 1] = -(g->s1 * tx + g->c1 * ty);
            }
            if (id >= 0 && id < D->k) {   /* -R2 tip */
                double tx = D->tip[id], ty = D->tip[D->k + id];
                col[r1] = -(g->c2 * tx - g->s2 * ty);
                col[r1 + 1] = -(g->s2 * tx + g->c2 * ty);
            }
        }
        closure_solve(G[0].w, G[1].w, col, z);
        for (int r = 0; r < 8; r++) J[r * ni + c] = -z[r];
    }
}

/* Velocity-quadratic closure terms R (thetad^2 v - 2 thetad S vd) (eq. 2.97), then gamma = -A^-1 (.) */
static void convective(const Link *L, const Leg *G, const double *qda, const double *qde, const double *qdp,
                       double *gamma)
{
    double wc[8];
    for (int leg = 0; leg < 2; leg++) {
        const Leg *g = &G[leg];
        for (int part = 0; part < 2; part++) {
            const Link *K = &L[2 * leg + part];
            double th = part ? qdp[2 + 3 * leg] : qda[leg];
            const double *v = part ? g->v2 : g->v1;
            double c = part ? g->c2 : g->c1, s = part ? g->s2 : g->s1;
            double vd[2] = {0.0, 0.0};
            if (qde) {
                for (int i = 0; i < K->k; i++) {
                    vd[0] += K->tip[i] * qde[K->e0 + i];
                    vd[1] += K->tip[K->k + i] * qde[K->e0 + i];
                }
            }
            double lx = th * th * v[0] + 2.0 * th * vd[1];
            double ly = th * th * v[1] - 2.0 * th * vd[0];
            int row = 4 * leg + 2 * part;
            wc[row] = c * lx - s * ly;
            wc[row + 1] = s * lx + c * ly;
        }
    }
    closure_solve(G[0].w, G[1].w, wc, gamma);
    for (int r = 0; r < 8; r++) gamma[r] = -gamma[r];
}

/* Mc (ni x ni, upper triangle): the configuration-independent part of M*: the proximal links'
 * blocks (their floating frame turns with q_a about a fixed pin) and every link's elastic block. */
static void rigid_mc(const Link *L, int ni, double *Mc)
{
    for (int i = 0; i < ni * ni; i++) Mc[i] = 0.0;
    for (int j = 0; j < 4; j++) {
        const Link *K = &L[j];
        const int s = K->s, k = K->k, e = 2 + K->e0;
        const double *M0 = K->M0;
        if ((j % 2) == 0) {
            const int a = j / 2;
            Mc[a * ni + a] += M0[2 * s + 2];
            for (int q = 0; q < k; q++) Mc[a * ni + e + q] += 0.5 * (M0[2 * s + 3 + q] + M0[(3 + q) * s + 2]);
        }
        for (int q = 0; q < k; q++)
            for (int q2 = q; q2 < k; q2++)
                Mc[(e + q) * ni + e + q2] += q2 == q ? M0[(3 + q) * s + 3 + q]
                                                     : 0.5 * (M0[(3 + q) * s + 3 + q2] + M0[(3 + q2) * s + 3 + q]);
    }
}

/* M* (ni x ni) and H* (ni) of the undeformed mechanism at (q_a, qd_a) with the rigid passive
 * coordinates q_p (Gin: their legs_of if known, else NULL); J (8 ni), gam (8), qdp (8), A, B (ni x 8) are work space.  1 at a type II
 * singularity, else 0. */
static int rigid_one(const Link *L, int ni, double mt, double g0, double g1, int has_g, double tol,
                     const double *Mc, const double *qa, const double *qda, const double *qp, const Leg *Gin,
                     double *M, double *H, double *J, double *gam, double *qdp, double *A, double *B)
{
    double PR[2][MAXNI][3], Q[MAXNI + 8], Hv[MAXNI], Mw[3 + MAXK], fl[3 + MAXK];
    Leg G[2];
    if (Gin) { G[0] = Gin[0]; G[1] = Gin[1]; } else legs_of(L, qa, NULL, qp, G);
    if (singular(G, tol)) return 1;
    jacobian(L, G, ni, J);
    for (int r = 0; r < 8; r++) qdp[r] = J[r * ni] * qda[0] + J[r * ni + 1] * qda[1];
    convective(L, G, qda, NULL, qdp, gam);
    memcpy(M, Mc, sizeof(double) * (size_t)ni * ni);
    for (int i = 0; i < ni; i++) Hv[i] = 0.0;
    /* distal links: the rotated Jacobian rows PR = R^T J_(x, y, theta) (ni x 3), T = PR M0_rr */
    for (int leg = 0; leg < 2; leg++) {
        const Link *K = &L[2 * leg + 1];
        const int s = K->s, p0 = 3 * leg;
        const double *M0 = K->M0;
        const double c = G[leg].c2, sn = G[leg].s2;
        for (int i = 0; i < ni; i++) {
            double jx = J[p0 * ni + i], jy = J[(p0 + 1) * ni + i];
            double pr0 = c * jx + sn * jy, pr1 = -sn * jx + c * jy, pr2 = J[(p0 + 2) * ni + i];
            PR[leg][i][0] = pr0; PR[leg][i][1] = pr1; PR[leg][i][2] = pr2;
            for (int b = 0; b < 3; b++) {
                A[i * 8 + 3 * leg + b] = pr0 * M0[b] + pr1 * M0[s + b] + pr2 * M0[2 * s + b];
                B[i * 8 + 3 * leg + b] = PR[leg][i][b];
            }
        }
    }
    for (int i = 0; i < ni; i++) {   /* the payload (zero columns without one) */
        A[i * 8 + 6] = mt * J[6 * ni + i]; A[i * 8 + 7] = mt * J[7 * ni + i];
        B[i * 8 + 6] = J[6 * ni + i]; B[i * 8 + 7] = J[7 * ni + i];
    }
    for (int i = 0; i < ni; i++) {
        const double *ai = A + i * 8;
        double *Mi = M + i * ni;
        for (int jj = i; jj < ni; jj++) {
            const double *bj = B + jj * 8;
            Mi[jj] += ((ai[0] * bj[0] + ai[1] * bj[1]) + (ai[2] * bj[2] + ai[3] * bj[3]))
                      + ((ai[4] * bj[4] + ai[5] * bj[5]) + (ai[6] * bj[6] + ai[7] * bj[7]));
        }
    }
    /* distal links: rigid-elastic coupling PR M0_re (upper triangle) */
    for (int leg = 0; leg < 2; leg++) {
        const Link *K = &L[2 * leg + 1];
        const int s = K->s, k = K->k, e = 2 + K->e0;
        const double *M0 = K->M0;
        for (int i = 0; i < ni; i++) {
            const double *pr = PR[leg][i];
            for (int q = 0; q < k; q++) {
                double cr = pr[0] * M0[3 + q] + pr[1] * M0[s + 3 + q] + pr[2] * M0[2 * s + 3 + q];
                int cc = e + q;
                if (i < cc) M[i * ni + cc] += cr;
                else if (i > cc) M[cc * ni + i] += cr;
                else M[i * ni + i] += 2.0 * cr;
            }
        }
    }
    /* velocity-quadratic link forces in the floating frame (closed_loop._velocity_forces) with
     * the rigid motion's link rates wl = (vx, vy, omega, 0, ...) and convective accelerations wa */
    for (int j = 0; j < 4; j++) {
        const Link *K = &L[j];
        const int leg = j / 2, prox = (j % 2) == 0, s = K->s, k = K->k, e = 2 + K->e0;
        const double *M0 = K->M0;
        double w0 = 0.0, w1 = 0.0, w2, a0 = 0.0, a1 = 0.0, a2 = 0.0;
        if (prox) {
            w2 = qda[leg];
        } else {
            const int p0 = 3 * leg;
            const double c = G[leg].c2, sn = G[leg].s2;
            double vx = qdp[p0], vy = qdp[p0 + 1], gx = gam[p0], gy = gam[p0 + 1];
            w0 = c * vx + sn * vy; w1 = -sn * vx + c * vy; w2 = qdp[p0 + 2];
            a0 = c * gx + sn * gy; a1 = -sn * gx + c * gy; a2 = gam[p0 + 2];
        }
        for (int i = 0; i < s; i++) {
            const double *Mr = M0 + i * s;
            Mw[i] = Mr[0] * w0 + Mr[1] * w1 + Mr[2] * w2;
            fl[i] = Mr[0] * a0 + Mr[1] * a1 + Mr[2] * a2 + w2 * (Mr[0] * w1 - Mr[1] * w0);
        }
        fl[0] += -w2 * Mw[1];
        fl[1] += w2 * Mw[0];
        for (int q = 0; q < k; q++) {   /* -1/2 w^T dM_q w (only the rigid 3 x 3 block: w_e = 0) */
            const double *dM = K->dM0 + (Py_ssize_t)q * s * s;
            double dot = 0.0;
            for (int i = 0; i < 3; i++) {
                const double wi = i == 0 ? w0 : (i == 1 ? w1 : w2);
                dot += (dM[i * s] * w0 + dM[i * s + 1] * w1 + dM[i * s + 2] * w2) * wi;
            }
            fl[3 + q] -= 0.5 * dot;
        }
        fl[2] -= -w0 * Mw[1] + w1 * Mw[0];
        if (prox) {
            Hv[leg] += fl[2];
        } else {
            for (int i = 0; i < ni; i++) Hv[i] += PR[leg][i][0] * fl[0] + PR[leg][i][1] * fl[1] + PR[leg][i][2] * fl[2];
        }
        for (int q = 0; q < k; q++) Hv[e + q] += fl[3 + q];
    }
    if (mt != 0.0)
        for (int i = 0; i < ni; i++) Hv[i] += mt * (J[6 * ni + i] * gam[6] + J[7 * ni + i] * gam[7]);
    for (int i = 0; i < ni; i++)   /* mirror the upper triangle */
        for (int jj = i + 1; jj < ni; jj++) M[jj * ni + i] = M[i * ni + jj];
    /* gravity: H_g = -(Q_i + J^T Q_p) (closed_loop._gravity, q_e = 0) */
    for (int i = 0; i < ni + 8; i++) Q[i] = 0.0;
    if (has_g) {
        for (int j = 0; j < 4; j++) {
            const Link *K = &L[j];
            const int leg = j / 2, prox = (j % 2) == 0;
            const double c = prox ? G[leg].c1 : G[leg].c2, sn = prox ? G[leg].s1 : G[leg].s2;
            const double m = K->mass, cmx = 0.5 * K->length, cmy = 0.0;
            if (!prox) { Q[ni + 3 * leg] += m * g0; Q[ni + 3 * leg + 1] += m * g1; }
            const int th = prox ? leg : ni + 2 + 3 * leg;
            Q[th] += m * (g0 * (-c * cmy - sn * cmx) + g1 * (-sn * cmy + c * cmx));
            const double gl0 = g0 * c + g1 * sn, gl1 = -g0 * sn + g1 * c;
            for (int q = 0; q < K->k; q++) Q[2 + K->e0 + q] += m * (gl0 * K->phi[q] + gl1 * K->phi[K->k + q]);
        }
        Q[ni + 6] += mt * g0;
        Q[ni + 7] += mt * g1;
    }
    for (int i = 0; i < ni; i++) {
        double acc = Q[i];
        for (int p = 0; p < 8; p++) acc += J[p * ni + i] * Q[ni + p];
        H[i] = Hv[i] - acc;
    }
    return 0;
}

/* rigid_terms(q_a, qd_a, q_p, li, ld, params, ne, M, H, J, gamma, qd_p) -> -1 or first singular index
 * q_a, qd_a (n, 2), q_p (n, 8); params = (a, tool_mass, g0, g1, singular_tol, has_gravity);
 * outputs M (n, ni, ni), H (n, ni), J (n, 8, ni), gamma (n, 8), qd_p (n, 8), ni = 2 + ne; J, gamma and
 * qd_p may all be empty buffers (not wanted: the linearised model needs M and H only). */
static PyObject *rigid_terms(PyObject *self, PyObject *args)
{
    Py_buffer qab, qdab, qpb, lib, ldb, pb, Mb, Hb, Jb, gb, qdpb;
    int ne;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*iw*w*w*w*w*", &qab, &qdab, &qpb, &lib, &ldb, &pb, &ne,
                          &Mb, &Hb, &Jb, &gb, &qdpb))
        return NULL;
    Py_buffer *all[] = {&qab, &qdab, &qpb, &lib, &ldb, &pb, &Mb, &Hb, &Jb, &gb, &qdpb};
    Link L[4];
    Py_ssize_t n = qab.len / (Py_ssize_t)(2 * sizeof(double));
    int ni = 2 + ne;
    const double *par = pb.buf;
    const int aux_none = Jb.len == 0 && gb.len == 0 && qdpb.len == 0;   /* J, gamma, qd_p not wanted */
    int ok = ne >= 0 && ne <= 4 * MAXK && lib.len >= 8 * (Py_ssize_t)sizeof(long long) && pb.len >= 6 * (Py_ssize_t)sizeof(double)
             && parse_links(lib.buf, ldb.buf, ldb.len / (Py_ssize_t)sizeof(double), L, ne) == 0
             && qdab.len >= qab.len && qpb.len >= 4 * qab.len
             && Mb.len >= (Py_ssize_t)sizeof(double) * n * ni * ni && Hb.len >= (Py_ssize_t)sizeof(double) * n * ni
             && (aux_none || (Jb.len >= (Py_ssize_t)sizeof(double) * n * 8 * ni && gb.len >= (Py_ssize_t)sizeof(double) * n * 8
                              && qdpb.len >= (Py_ssize_t)sizeof(double) * n * 8));
    if (!ok) {
        for (int i = 0; i < 11; i++) PyBuffer_Release(all[i]);
        PyErr_SetString(PyExc_ValueError, "rigid_terms: bad arguments");
        return NULL;
    }
    const double mt = par[1], g0 = par[2], g1 = par[3], tol = par[4];
    const int has_g = par[5] != 0.0;
    /* Mc: the configuration-independent part of M (upper triangle): the proximal links' blocks
     * (their floating frame turns with q_a about a fixed pin) and every link's elastic block.
     * A, B (ni x 8): the rank-8 update M += A B^T (upper triangle) of the distal links' rigid blocks
     * PR M0_rr PR^T and of the payload mt (J6^T J6 + J7^T J7), rebuilt at each configuration. */
    double *Mc = malloc(sizeof(double) * (size_t)ni * ni);
    double *A = malloc(sizeof(double) * (size_t)ni * 8), *B = malloc(sizeof(double) * (size_t)ni * 8);
    if (!Mc || !A || !B) {
        free(Mc); free(A); free(B);
        for (int i = 0; i < 11; i++) PyBuffer_Release(all[i]);
        return PyErr_NoMemory();
    }
    rigid_mc(L, ni, Mc);
    long bad = -1;
    Py_BEGIN_ALLOW_THREADS
    double Jl[8 * MAXNI], gl[8], ql[8];
    for (Py_ssize_t t = 0; t < n; t++) {
        const double *qa = (const double *)qab.buf + 2 * t, *qda = (const double *)qdab.buf + 2 * t;
        const double *qp = (const double *)qpb.buf + 8 * t;
        double *M = (double *)Mb.buf + t * ni * ni, *H = (double *)Hb.buf + t * ni;
        double *J = aux_none ? Jl : (double *)Jb.buf + t * 8 * ni;
        double *gam = aux_none ? gl : (double *)gb.buf + 8 * t, *qdp = aux_none ? ql : (double *)qdpb.buf + 8 * t;
        if (rigid_one(L, ni, mt, g0, g1, has_g, tol, Mc, qa, qda, qp, NULL, M, H, J, gam, qdp, A, B)) {
            bad = (long)t;
            break;
        }
    }
    Py_END_ALLOW_THREADS
    free(Mc); free(A); free(B);
    for (int i = 0; i < 11; i++) PyBuffer_Release(all[i]);
    return PyLong_FromLong(bad);
}

/* elastic_motion(q_a, q_e, q_p (guess, overwritten), qd_a, qd_e, qdd_a, qdd_e, li, ld, params, ne, X, V, A)
 * -> -1, or (index, code): code 1 singular, 2 closure did not converge.
 * params = (a, tol, max_iter, singular_tol).  Newton on Psi = 0 (eqs. 2.86-2.89) from the guess,
 * then qd_p = J qd_i (eq. 2.96) and qdd_p = J qdd_i + gamma (eq. 2.97) at the deformed pose. */
static PyObject *elastic_motion(PyObject *self, PyObject *args)
{
    Py_buffer qab, qeb, qpb, qdab, qdeb, qddab, qddeb, lib, ldb, pb, Xb, Vb, Ab;
    int ne;
    if (!PyArg_ParseTuple(args, "y*y*w*y*y*y*y*y*y*y*iw*w*w*", &qab, &qeb, &qpb, &qdab, &qdeb, &qddab, &qddeb,
                          &lib, &ldb, &pb, &ne, &Xb, &Vb, &Ab))
        return NULL;
    Py_buffer *all[] = {&qab, &qeb, &qpb, &qdab, &qdeb, &qddab, &qddeb, &lib, &ldb, &pb, &Xb, &Vb, &Ab};
    Link L[4];
    Py_ssize_t n = qab.len / (Py_ssize_t)(2 * sizeof(double));
    int ni = 2 + ne;
    const double *par = pb.buf;
    Py_ssize_t d = (Py_ssize_t)sizeof(double);
    int ok = ne >= 0 && ne <= 4 * MAXK && pb.len >= 4 * d && lib.len >= 8 * (Py_ssize_t)sizeof(long long)
             && parse_links(lib.buf, ldb.buf, ldb.len / d, L, ne) == 0
             && qeb.len >= d * n * ne && qpb.len >= d * n * 8 && qdab.len >= d * n * 2 && qdeb.len >= d * n * ne
             && qddab.len >= d * n * 2 && qddeb.len >= d * n * ne && Xb.len >= d * n * 2 && Vb.len >= d * n * 2
             && Ab.len >= d * n * 2;
    if (!ok) {
        for (int i = 0; i < 13; i++) PyBuffer_Release(all[i]);
        PyErr_SetString(PyExc_ValueError, "elastic_motion: bad arguments");
        return NULL;
    }
    const double a = par[0], tol = par[1], stol = par[3];
    const int max_iter = (int)par[2];
    long bad = -1, code = 0;
    Py_BEGIN_ALLOW_THREADS
    double J[8 * MAXNI], res[8], dz[8], gam[8], qdp[8], qdi[MAXNI], qddi[MAXNI];
    for (Py_ssize_t t = 0; t < n && bad < 0; t++) {
        const double *qa = (const double *)qab.buf + 2 * t, *qe = (const double *)qeb.buf + ne * t;
        double *qp = (double *)qpb.buf + 8 * t;
        Leg G[2];
        int conv = 0;
        for (int it = 0; it <= max_iter; it++) {
            legs_of(L, qa, qe, qp, G);
            double err = 0.0;
            for (int leg = 0; leg < 2; leg++) {
                const Leg *g = &G[leg];
                double bx = leg == 0 ? -a : a;
                res[4 * leg] = qp[3 * leg] - (g->c1 * g->v1[0] - g->s1 * g->v1[1]) - bx;
                res[4 * leg + 1] = qp[3 * leg + 1] - (g->s1 * g->v1[0] + g->c1 * g->v1[1]);
                res[4 * leg + 2] = qp[6] - qp[3 * leg] - (g->c2 * g->v2[0] - g->s2 * g->v2[1]);
                res[4 * leg + 3] = qp[7] - qp[3 * leg + 1] - (g->s2 * g->v2[0] + g->c2 * g->v2[1]);
            }
            for (int r = 0; r < 8; r++) if (!(fabs(res[r]) <= err)) err = fabs(res[r]);
            if (err <= tol) { conv = 1; break; }
            if (it == max_iter) break;
            if (singular(G, stol)) { bad = (long)t; code = 1; break; }
            closure_solve(G[0].w, G[1].w, res, dz);
            for (int r = 0; r < 8; r++) qp[r] -= dz[r];
        }
        if (bad >= 0) break;
        if (!conv) { bad = (long)t; code = 2; break; }
        if (singular(G, stol)) { bad = (long)t; code = 1; break; }
        jacobian(L, G, ni, J);
        const double *qda = (const double *)qdab.buf + 2 * t, *qde = (const double *)qdeb.buf + ne * t;
        const double *qdda = (const double *)qddab.buf + 2 * t, *qdde = (const double *)qddeb.buf + ne * t;
        qdi[0] = qda[0]; qdi[1] = qda[1]; qddi[0] = qdda[0]; qddi[1] = qdda[1];
        for (int i = 0; i < ne; i++) { qdi[2 + i] = qde[i]; qddi[2 + i] = qdde[i]; }
        for (int r = 0; r < 8; r++) {
            double acc = 0.0;
            for (int i = 0; i < ni; i++) acc += J[r * ni + i] * qdi[i];
            qdp[r] = acc;
        }
        convective(L, G, qda, qde, qdp, gam);
        double *X = (double *)Xb.buf + 2 * t, *V = (double *)Vb.buf + 2 * t, *A = (double *)Ab.buf + 2 * t;
        for (int r = 0; r < 2; r++) {
            double acc = 0.0;
            for (int i = 0; i < ni; i++) acc += J[(6 + r) * ni + i] * qddi[i];
            X[r] = qp[6 + r];
            V[r] = qdp[6 + r];
            A[r] = acc + gam[6 + r];
        }
    }
    Py_END_ALLOW_THREADS
    for (int i = 0; i < 13; i++) PyBuffer_Release(all[i]);
    if (bad < 0) return PyLong_FromLong(-1);
    return Py_BuildValue("(ll)", bad, code);
}

/* node_mv(M, H, idx, x, r0, nr, c0, out): out[k] = M[idx[k], r0:r0+nr, c0:c0+nc] x[k] + H[idx[k], r0:r0+nr]
 * for the nodes k of a time grid whose matrices are rows idx[k] of the table M (u, ld, ld), H (u, ld);
 * x (n, nc), out (n, nr); float64 (idx int64), C-contiguous.  The forcing and the torques of the
 * linearised model (adeptsim.dynamics.idm). */
static PyObject *node_mv(PyObject *self, PyObject *args)
{
    Py_buffer Mb, Hb, ib, xb, ob;
    int ld, r0, nr, c0, nc;
    if (!PyArg_ParseTuple(args, "y*y*y*y*iiiiiw*", &Mb, &Hb, &ib, &xb, &ld, &r0, &nr, &c0, &nc, &ob))
        return NULL;
    Py_buffer *all[] = {&Mb, &Hb, &ib, &xb, &ob};
    const Py_ssize_t d = (Py_ssize_t)sizeof(double);
    Py_ssize_t n = ib.len / (Py_ssize_t)sizeof(long long);
    Py_ssize_t u = ld > 0 ? Mb.len / (d * ld * ld) : 0;
    const long long *idx = ib.buf;
    int ok = ld > 0 && r0 >= 0 && nr >= 0 && r0 + nr <= ld && c0 >= 0 && nc >= 0 && c0 + nc <= ld
             && Hb.len >= d * u * ld && xb.len >= d * n * nc && ob.len >= d * n * nr;
    for (Py_ssize_t k = 0; ok && k < n; k++) ok = idx[k] >= 0 && idx[k] < u;
    if (!ok) {
        for (int i = 0; i < 5; i++) PyBuffer_Release(all[i]);
        PyErr_SetString(PyExc_ValueError, "node_mv: bad arguments");
        return NULL;
    }
    const double *M = Mb.buf, *H = Hb.buf, *x = xb.buf;
    double *out = ob.buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k < n; k++) {
        const double *Mk = M + idx[k] * ld * ld, *Hk = H + idx[k] * ld, *xk = x + k * nc;
        double *ok_ = out + k * nr;
        for (int r = 0; r < nr; r++) {
            const double *row = Mk + (Py_ssize_t)(r0 + r) * ld + c0;
            double acc = 0.0;
            for (int c = 0; c < nc; c++) acc += row[c] * xk[c];
            ok_[r] = acc + Hk[r0 + r];
        }
    }
    Py_END_ALLOW_THREADS
    for (int i = 0; i < 5; i++) PyBuffer_Release(all[i]);
    Py_RETURN_NONE;
}

/* ------------------------------------------------------------------ the direct model stepped in C
 * 5. direct_step: the direct dynamic model (eq. 2.46) of the linearised formulation (M*, H* of the
 *    undeformed mechanism at (q_a, qd_a), the coefficients of adeptsim.dynamics.idm) integrated by
 *    the implicit Newmark scheme of newmark (average acceleration), with an optional sampled joint
 *    controller evaluated inside the step at its servo instants (adeptsim.dynamics.stepping, whose
 *    numpy implementation of the same stepping is the reference; adeptsim.control builds the gains).
 * It evaluates M*, H* with rigid_mc and rigid_one, the functions rigid_terms loops over.
 */

/* Rigid loop closure (q_e = 0): Newton on Psi = 0 from the guess q_p (overwritten), the iteration
 * of elastic_motion and closed_loop.solve_passive; G (2) the legs at the closed q_p.  0, 1
 * singular, 2 no convergence. */
static int close_rigid(const Link *L, double a, const double *qa, double *qp, double tol, int max_iter, double stol,
                       Leg *G)
{
    double res[8], dz[8];
    for (int it = 0; it <= max_iter; it++) {
        legs_of(L, qa, NULL, qp, G);
        double err = 0.0;
        for (int leg = 0; leg < 2; leg++) {
            const Leg *g = &G[leg];
            double bx = leg == 0 ? -a : a;
            res[4 * leg] = qp[3 * leg] - (g->c1 * g->v1[0] - g->s1 * g->v1[1]) - bx;
            res[4 * leg + 1] = qp[3 * leg + 1] - (g->s1 * g->v1[0] + g->c1 * g->v1[1]);
            res[4 * leg + 2] = qp[6] - qp[3 * leg] - (g->c2 * g->v2[0] - g->s2 * g->v2[1]);
            res[4 * leg + 3] = qp[7] - qp[3 * leg + 1] - (g->s2 * g->v2[0] + g->c2 * g->v2[1]);
        }
        for (int r = 0; r < 8; r++) if (!(fabs(res[r]) <= err)) err = fabs(res[r]);
        if (err <= tol) return 0;
        if (it == max_iter) break;
        if (singular(G, stol)) return 1;
        closure_solve(G[0].w, G[1].w, res, dz);
        for (int r = 0; r < 8; r++) qp[r] -= dz[r];
    }
    return 2;
}

/* Solve S y = r in place (S overwritten): Cholesky if sym and positive definite, else LU (S0 the
 * matrix again for the LU).  0 or -1 (singular). */
static int solve_sys(double *S, const double *S0, double *dinv, int *piv, double *r, int m, int sym)
{
    if (sym && chol(S, dinv, m) == 0) { chol_solve(S, dinv, r, m); return 0; }
    memcpy(S, S0, sizeof(double) * (size_t)m * m);
    if (lu(S, piv, m) != 0) return -1;
    lu_solve(S, piv, r, m);
    return 0;
}

/* Factor S (S0 its copy) by Cholesky if sym and positive definite (1), else LU (2); -1 singular. */
static int factor_sys(double *S, const double *S0, double *dinv, int *piv, int m, int sym)
{
    if (sym && chol(S, dinv, m) == 0) return 1;
    memcpy(S, S0, sizeof(double) * (size_t)m * m);
    return lu(S, piv, m) == 0 ? 2 : -1;
}

static void solve_fact(const double *S, const double *dinv, const int *piv, double *r, int m, int f)
{
    if (f == 1) chol_solve(S, dinv, r, m); else lu_solve(S, piv, r, m);
}

/* The sampled joint controller at a servo instant (adeptsim.dynamics.stepping): encoder
 * quantisation of the measured angles, backward difference of the joint error, PID with per-node 2 x 2 gain
 * matrices (conditional integration while a motor saturates), optionally premultiplied by the
 * rigid reduced mass M*_aa of the current configuration (computed torque), plus the feedforward
 * when it is held with the feedback.  Writes the new command u (2). */
typedef struct {
    double ts, res, e_prev[2], integ[2];
    int first, ct, hold_ff, sat[2];
} Servo;

static void servo_update(Servo *S, const double *q, const double *qd, const double *ref, const double *gn,
                         const double *ff, const double *M, int ni, double *u)
{
    double qm[2], e[2], ed[2], w[2];
    for (int i = 0; i < 2; i++) {
        qm[i] = S->res > 0.0 ? S->res * nearbyint(q[i] / S->res) : q[i];
        e[i] = ref[i] - qm[i];
        /* the error of the sample before the first one: from the reference and actual rates */
        const double ep = S->first ? e[i] - S->ts * (ref[2 + i] - qd[i]) : S->e_prev[i];
        ed[i] = (e[i] - ep) / S->ts;
    }
    const double *kp = gn, *kd = gn + 4, *ki = gn + 8;
    for (int i = 0; i < 2; i++) {
        double push = ki[2 * i] * e[0] + ki[2 * i + 1] * e[1];
        if (!(S->sat[i] && push * (double)S->sat[i] > 0.0)) S->integ[i] += S->ts * e[i];
    }
    for (int i = 0; i < 2; i++)
        w[i] = kp[2 * i] * e[0] + kp[2 * i + 1] * e[1] + kd[2 * i] * ed[0] + kd[2 * i + 1] * ed[1]
               + ki[2 * i] * S->integ[0] + ki[2 * i + 1] * S->integ[1];
    for (int i = 0; i < 2; i++) {
        u[i] = S->ct ? M[i * ni] * w[0] + M[i * ni + 1] * w[1] : w[i];
        if (S->hold_ff) u[i] += ff[i];
    }
    S->e_prev[0] = e[0]; S->e_prev[1] = e[1];
    S->first = 0;
}

/* direct_step(h, ff, ref, gains, servo, K, C, li, ld, dpar, ipar, z, qp, tau, its) -> (k_last, code)
 * The direct model (eq. 2.46, linearised formulation), with the rotor inertia J_r of the motors:
 *   (M*(q_a, qd_a) + blockdiag(J_r, 0)) qdd + H*(q_a, qd_a) + (0, K q_e + C qd_e) = (tau, 0)
 * on the nodes of h (n-1,) with the implicit Newmark step of newmark, M*, H* at the end-of-step
 * state: per step a fixed-point iteration on (q_a, qd_a) from the Newmark predictor with the
 * linearly extrapolated acceleration (the effective matrix factored in the first sweep, the next
 * sweeps solve with one refinement step on those factors), accepted when the estimated error of the accelerations,
 * rho / (1 - rho) |a_j - a_j-1| with the observed contraction rho of the q_a group, is below
 * tol times the running maximum of |a| per group q_a / q_e (floor 1e-3).
 * Torque at node k: tau_cmd = u_held + (hold_ff ? 0 : ff[k]), tau = clip(tau_cmd, +-tmax); u_held
 * changes at the servo nodes (servo[k] != 0), where the controller (servo_update) samples the state of
 * node k; a command is applied delay servo samples later (zero-order hold); the acceleration of a
 * servo node is recomputed with the new torque (its right limit), the zero-length step of newmark.
 * ff (n, 2), ref (n, 4) = (q_ref, qd_ref), gains (n, 12) = (kp, kd, ki) 2 x 2 row-major, servo (n,) int64;
 * K, C (ne, ne); dpar = (a, tool_mass, g0, g1, singular_tol, has_g, beta, gamma, tol, ts, res, tmax0,
 * tmax1, emax, qemax, closure_tol, integ0_0, integ0_1, J_r0, J_r1) (J_r: rotor inertia of the motors, added to
 * M*_aa); ipar = (ne, max_iter, delay, ct, hold_ff,
 * closure_max_iter, sym, czero).
 * z (n, 3 ni): row 0 holds (x0, v0, .) on entry (a0 is computed); qp (n, 8): row 0 a guess of the
 * rigid passive coordinates of q_a0; tau (n, 4) = (tau_cmd, tau); its (n,) int64 sweeps per step.
 * code: 0 complete, 1 type II singularity, 2 loop closure failed, 3 no convergence, 4 diverged
 * (non-finite, |q_a - q_ref| > emax or |q_e| > qemax), 5 singular effective matrix; k_last is
 * the last node computed. */
static PyObject *direct_step(PyObject *self, PyObject *args)
{
    Py_buffer hb, ffb, refb, gb, sb, Kb, Cb, lib, ldb, dpb, ipb, zb, qpb, tb, itb;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*y*y*y*y*y*w*w*w*w*", &hb, &ffb, &refb, &gb, &sb, &Kb, &Cb, &lib, &ldb,
                          &dpb, &ipb, &zb, &qpb, &tb, &itb))
        return NULL;
    Py_buffer *all[] = {&hb, &ffb, &refb, &gb, &sb, &Kb, &Cb, &lib, &ldb, &dpb, &ipb, &zb, &qpb, &tb, &itb};
    const Py_ssize_t d = (Py_ssize_t)sizeof(double), di = (Py_ssize_t)sizeof(long long);
    const Py_ssize_t n = hb.len / d + 1;
    const double *dp = dpb.buf;
    const long long *ip = ipb.buf;
    Link L[4];
    int ok = dpb.len >= 20 * d && ipb.len >= 8 * di;
    const int ne = ok ? (int)ip[0] : -1, ni = 2 + ne;
    ok = ok && ne >= 0 && ne <= 4 * MAXK && lib.len >= 8 * di && parse_links(lib.buf, ldb.buf, ldb.len / d, L, ne) == 0
         && ffb.len >= d * n * 2 && refb.len >= d * n * 4 && gb.len >= d * n * 12 && sb.len >= di * n
         && Kb.len >= d * ne * ne && Cb.len >= d * ne * ne && zb.len >= d * n * 3 * ni && qpb.len >= d * n * 8
         && tb.len >= d * n * 4 && itb.len >= di * n && ip[2] >= 0 && ip[1] >= 1;
    if (!ok) {
        for (int i = 0; i < 15; i++) PyBuffer_Release(all[i]);
        PyErr_SetString(PyExc_ValueError, "direct_step: bad arguments");
        return NULL;
    }
    const double *h = hb.buf, *ff = ffb.buf, *ref = refb.buf, *gains = gb.buf, *Kx = Kb.buf, *Cx = Cb.buf;
    const long long *servo = sb.buf;
    double *z = zb.buf, *QP = qpb.buf, *TAU = tb.buf;
    long long *its = itb.buf;
    const double a_off = dp[0], mt = dp[1], g0 = dp[2], g1 = dp[3], stol = dp[4], beta = dp[6], gamma = dp[7];
    const double tol = dp[8], tmax[2] = {dp[11], dp[12]}, emax = dp[13], qemax = dp[14], ctol = dp[15];
    const double jr0 = dp[18], jr1 = dp[19];
    const int has_g = dp[5] != 0.0, max_iter = (int)ip[1], delay = (int)ip[2], cmax = (int)ip[5];
    const int sym = ip[6] != 0, czero = ip[7] != 0;
    const size_t nn = (size_t)ni * ni;
    double *Mc = malloc(sizeof(double) * nn), *M = malloc(sizeof(double) * nn), *S = malloc(sizeof(double) * nn);
    double *S0 = malloc(sizeof(double) * nn), *W = malloc(sizeof(double) * (size_t)ni * (8 + 8 + 8 + 32));
    double *Hs = malloc(sizeof(double) * ni), *xp = malloc(sizeof(double) * ni), *vp = malloc(sizeof(double) * ni);
    double *r = malloc(sizeof(double) * ni), *al = malloc(sizeof(double) * ni), *ap = malloc(sizeof(double) * ni);
    double *dinv = malloc(sizeof(double) * ni), *queue = malloc(sizeof(double) * 2 * (size_t)(delay + 1));
    int *piv = malloc(sizeof(int) * ni);
    if (!Mc || !M || !S || !S0 || !W || !Hs || !xp || !vp || !r || !al || !ap || !dinv || !queue || !piv) {
        free(Mc); free(M); free(S); free(S0); free(W); free(Hs); free(xp); free(vp); free(r); free(al); free(ap);
        free(dinv); free(queue); free(piv);
        for (int i = 0; i < 15; i++) PyBuffer_Release(all[i]);
        return PyErr_NoMemory();
    }
    double *J = W, *gam = J + 8 * ni, *qdp = gam + 8, *A = qdp + 8, *B = A + 8 * ni;
    long k_last = 0, code = 0;
    Py_BEGIN_ALLOW_THREADS
    rigid_mc(L, ni, Mc);
    Servo sv = {dp[9], dp[10], {0.0, 0.0}, {dp[16], dp[17]}, 1, (int)ip[3], (int)ip[4], {0, 0}};
    double held[2] = {0.0, 0.0}, qpw[8], scale_a = 1e-3, scale_e = 1e-3;
    long long jsamp = 0;
    double e_h = -1.0, E[4 * MAXK * 4 * MAXK];
    /* the torque at node k from the held command */
#define TORQUE_AT(k) do { \
        for (int i_ = 0; i_ < 2; i_++) { \
            double c_ = held[i_] + (sv.hold_ff ? 0.0 : ff[2 * (k) + i_]); \
            double t_ = c_ > tmax[i_] ? tmax[i_] : (c_ < -tmax[i_] ? -tmax[i_] : c_); \
            TAU[4 * (k) + i_] = c_; TAU[4 * (k) + 2 + i_] = t_; \
            sv.sat[i_] = c_ > tmax[i_] ? 1 : (c_ < -tmax[i_] ? -1 : 0); \
        } } while (0)
    /* node 0: closure, coefficients, controller, acceleration from eq. 2.46 */
    {
        double *x = z, *v = z + ni, *a = z + 2 * ni;
        Leg G0[2];
        int c = close_rigid(L, a_off, x, QP, ctol, cmax, stol, G0);
        if (c) { code = c; goto done; }
        if (rigid_one(L, ni, mt, g0, g1, has_g, stol, Mc, x, v, QP, G0, M, Hs, J, gam, qdp, A, B)) { code = 1; goto done; }
        M[0] += jr0; M[ni + 1] += jr1;
        if (servo[0]) {
            double u[2];
            servo_update(&sv, x, v, ref, gains, ff, M, ni, u);
            for (int q = 0; q <= delay; q++) { queue[2 * q] = u[0]; queue[2 * q + 1] = u[1]; }
            held[0] = u[0]; held[1] = u[1];
            jsamp = 1;
        }
        TORQUE_AT(0);
        for (int i = 0; i < ni; i++) r[i] = -Hs[i];
        r[0] += TAU[2]; r[1] += TAU[3];
        for (int i = 0; i < ne; i++) {
            double s = 0.0;
            for (int j = 0; j < ne; j++) s += Kx[i * ne + j] * x[2 + j] + (czero ? 0.0 : Cx[i * ne + j] * v[2 + j]);
            r[2 + i] -= s;
        }
        memcpy(S, M, sizeof(double) * nn);
        if (solve_sys(S, M, dinv, piv, r, ni, 1)) { code = 5; goto done; }
        memcpy(a, r, sizeof(double) * ni);
        its[0] = 0;
        for (int i = 0; i < ni; i++) {
            double m_ = fabs(a[i]);
            if (i < 2) { if (m_ > scale_a) scale_a = m_; } else if (m_ > scale_e) scale_e = m_;
        }
    }
    for (Py_ssize_t k = 0; k + 1 < n; k++) {
        const double hk = h[k], cx = beta * hk * hk, cv = gamma * hk;
        const double *x = z + k * 3 * ni, *v = x + ni, *a = v + ni;
        double *x1 = z + (k + 1) * 3 * ni, *v1 = x1 + ni, *a1 = v1 + ni;
        TORQUE_AT(k + 1);
        /* predictor: the acceleration extrapolated linearly from the last two nodes */
        const double hprev = k > 0 ? h[k - 1] : 0.0;
        for (int i = 0; i < ni; i++) {
            xp[i] = x[i] + hk * v[i] + hk * hk * (0.5 - beta) * a[i];
            vp[i] = v[i] + hk * (1.0 - gamma) * a[i];
            ap[i] = (hprev > 0.0 && hk > 0.0) ? a[i] + (a[i] - a[i - 3 * ni]) * (hk / hprev) : a[i];
        }
        /* the force of the elastic coordinates at the predicted state */
        double fe[4 * MAXK];
        for (int i = 0; i < ne; i++) {
            double s = 0.0;
            for (int j = 0; j < ne; j++) s += Kx[i * ne + j] * xp[2 + j] + (czero ? 0.0 : Cx[i * ne + j] * vp[2 + j]);
            fe[i] = s;
        }
        memcpy(qpw, QP + 8 * k, sizeof qpw);
        double dprev_a = 0.0, dprev_e = 0.0;
        int conv = 0, it, fact = 0;
        for (it = 1; it <= max_iter; it++) {
            double qe_[2], qde_[2];
            for (int i = 0; i < 2; i++) { qe_[i] = xp[i] + cx * ap[i]; qde_[i] = vp[i] + cv * ap[i]; }
            Leg Gw[2];
            int c = close_rigid(L, a_off, qe_, qpw, ctol, cmax, stol, Gw);
            if (c) { code = c; break; }
            if (rigid_one(L, ni, mt, g0, g1, has_g, stol, Mc, qe_, qde_, qpw, Gw, M, Hs, J, gam, qdp, A, B)) { code = 1; break; }
            M[0] += jr0; M[ni + 1] += jr1;
            if (hk != e_h) {   /* E = beta h^2 K + gamma h C of this step length */
                for (int i = 0; i < ne * ne; i++) E[i] = cx * Kx[i] + (czero ? 0.0 : cv * Cx[i]);
                e_h = hk;
            }
            memcpy(S0, M, sizeof(double) * nn);
            for (int i = 0; i < ne; i++)
                for (int j = 0; j < ne; j++) S0[(2 + i) * ni + 2 + j] += E[i * ne + j];
            for (int i = 0; i < ni; i++) r[i] = -Hs[i];
            r[0] += TAU[4 * (k + 1) + 2]; r[1] += TAU[4 * (k + 1) + 3];
            for (int i = 0; i < ne; i++) r[2 + i] -= fe[i];
            if (it == 1) {
                memcpy(S, S0, sizeof(double) * nn);
                fact = factor_sys(S, S0, dinv, piv, ni, sym);
                if (fact < 0) { code = 5; break; }
                solve_fact(S, dinv, piv, r, ni, fact);
            } else {   /* a refinement step with the factors of the first sweep: S_j a = r_j */
                for (int i = 0; i < ni; i++) {
                    double s_ = r[i];
                    for (int j = 0; j < ni; j++) s_ -= S0[i * ni + j] * al[j];
                    r[i] = s_;
                }
                solve_fact(S, dinv, piv, r, ni, fact);
                for (int i = 0; i < ni; i++) r[i] += al[i];
            }
            double da = 0.0, de = 0.0;
            for (int i = 0; i < ni; i++) {
                double dd = fabs(r[i] - ap[i]);
                if (i < 2) { if (dd > da) da = dd; } else if (dd > de) de = dd;
            }
            memcpy(al, r, sizeof(double) * ni);
            if (hk == 0.0) { conv = 1; break; }      /* the state does not move: the coefficients are exact */
            if (it > 1) {
                const double rho = dprev_a > 0.0 ? da / dprev_a : 0.0;
                const double fac = rho < 0.5 ? rho / (1.0 - rho) : 1e300;
                const int ok_a = da <= 1e-3 * tol * scale_a || fac * da <= tol * scale_a;
                const int ok_e = de <= 1e-3 * tol * scale_e || fac * de <= tol * scale_e;
                if (ok_a && ok_e) { conv = 1; break; }
            }
            dprev_a = da; dprev_e = de;
            memcpy(ap, r, sizeof(double) * ni);
        }
        (void)dprev_e;
        its[k + 1] = it > max_iter ? max_iter : it;
        if (code) break;
        if (!conv) { code = 3; break; }
        for (int i = 0; i < ni; i++) {
            a1[i] = al[i];
            x1[i] = xp[i] + cx * al[i];
            v1[i] = vp[i] + cv * al[i];
        }
        memcpy(QP + 8 * (k + 1), qpw, sizeof qpw);
        k_last = (long)(k + 1);
        /* divergence */
        int bad = 0;
        for (int i = 0; i < 3 * ni; i++) if (!isfinite(x1[i])) bad = 1;
        for (int i = 0; i < 2; i++) if (!(fabs(x1[i] - ref[4 * (k + 1) + i]) <= emax)) bad = 1;
        for (int i = 0; i < ne; i++) if (!(fabs(x1[2 + i]) <= qemax)) bad = 1;
        if (bad) { code = 4; break; }
        if (servo[k + 1]) {
            double u[2], t_old[2] = {TAU[4 * (k + 1) + 2], TAU[4 * (k + 1) + 3]};
            servo_update(&sv, x1, v1, ref + 4 * (k + 1), gains + 12 * (k + 1), ff + 2 * (k + 1), M, ni, u);
            if (jsamp == 0) for (int q = 0; q <= delay; q++) { queue[2 * q] = u[0]; queue[2 * q + 1] = u[1]; }
            const long long slot = jsamp % (delay + 1);
            /* the slot holds the command of sample jsamp - (delay + 1) ... replaced after use */
            queue[2 * slot] = u[0]; queue[2 * slot + 1] = u[1];
            const long long use = (jsamp - delay) % (delay + 1);
            const long long us = jsamp >= delay ? use : 0;
            held[0] = queue[2 * us]; held[1] = queue[2 * us + 1];
            jsamp++;
            TORQUE_AT(k + 1);
            const double dt0 = TAU[4 * (k + 1) + 2] - t_old[0], dt1 = TAU[4 * (k + 1) + 3] - t_old[1];
            if (dt0 != 0.0 || dt1 != 0.0) {   /* the jump of the held torque: a_k+1 -> its right limit */
                for (int i = 0; i < ni; i++) r[i] = 0.0;
                r[0] = dt0; r[1] = dt1;
                memcpy(S, M, sizeof(double) * nn);
                if (solve_sys(S, M, dinv, piv, r, ni, 1)) { code = 5; break; }
                for (int i = 0; i < ni; i++) a1[i] += r[i];
            }
        }
        for (int i = 0; i < ni; i++) {
            double m_ = fabs(a1[i]);
            if (i < 2) { if (m_ > scale_a) scale_a = m_; } else if (m_ > scale_e) scale_e = m_;
        }
    }
done:
#undef TORQUE_AT
    Py_END_ALLOW_THREADS
    free(Mc); free(M); free(S); free(S0); free(W); free(Hs); free(xp); free(vp); free(r); free(al); free(ap);
    free(dinv); free(queue); free(piv);
    for (int i = 0; i < 15; i++) PyBuffer_Release(all[i]);
    return Py_BuildValue("(ll)", k_last, code);
}

static PyMethodDef methods[] = {
    {"newmark", newmark, METH_VARARGS, "Newmark recurrence of a linear time-varying system (see the C source)."},
    {"rigid_terms", rigid_terms, METH_VARARGS, "M*, H* of the reduced model along a rigid motion (see the C source)."},
    {"elastic_motion", elastic_motion, METH_VARARGS, "End-effector motion of the deformed mechanism (see the C source)."},
    {"node_mv", node_mv, METH_VARARGS, "Per-node matrix-vector products with tabled matrices (see the C source)."},
    {"direct_step", direct_step, METH_VARARGS, "Direct model (eq. 2.46) stepped with a sampled joint controller (see the C source)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_engine", NULL, -1, methods};

PyMODINIT_FUNC PyInit__engine(void) { return PyModule_Create(&module); }
