/* 1. newmark and 4. node_mv: the linearised model over a time grid whose nodes read their matrices
 * from a table of distinct configurations (row idx[k]).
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
#include "engine.h"

/* newmark(h, idx, M, K, C, f, z, m, k_varies, c_varies, beta, gamma, flags, ld, off) -> index of a singular step or -1
 * flags: 1 = the matrices are symmetric (Cholesky, else LU), 2 = C is zero (skipped).
 * M rows are (ld, ld) matrices whose block [off, off + m) is the mass matrix (ld = m, off = 0: M itself).
 * h (n-1,), idx (n,) int64 rows of M, M (u, m, m), K (m, m) or (n, m, m), C likewise, f (n, m):
 * float64 (idx int64), C-contiguous.
 * z (n, 3m) writable: row 0 holds (x0, v0, a0) on entry; rows 1..n-1 are filled. */
PyObject *newmark(PyObject *self, PyObject *args)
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

/* node_mv(M, H, idx, x, r0, nr, c0, out): out[k] = M[idx[k], r0:r0+nr, c0:c0+nc] x[k] + H[idx[k], r0:r0+nr]
 * for the nodes k of a time grid whose matrices are rows idx[k] of the table M (u, ld, ld), H (u, ld);
 * x (n, nc), out (n, nr); float64 (idx int64), C-contiguous.  The forcing and the torques of the
 * linearised model (adeptsim.dynamics.idm). */
PyObject *node_mv(PyObject *self, PyObject *args)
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
