/* 2. rigid_terms: the reduced model M*, H* of eqs. 2.44-2.45 along a rigid motion (q_e = 0,
 *    qd_e = 0), from rigid_mc (its configuration-independent part) and rigid_one (one
 *    configuration), which direct_step also uses. */
#include "engine.h"

/* Mc (ni x ni, upper triangle): the configuration-independent part of M*: the proximal links'
 * blocks (their floating frame turns with q_a about a fixed pin) and every link's elastic block. */
void rigid_mc(const Link *L, int ni, double *Mc)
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
int rigid_one(const Link *L, int ni, double mt, double g0, double g1, int has_g, double tol,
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
PyObject *rigid_terms(PyObject *self, PyObject *args)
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
