/* 3. elastic_motion: the end-effector motion of the deformed mechanism (loop closure by Newton,
 *    velocity and acceleration by eqs. 2.96-2.97). */
#include "engine.h"

/* elastic_motion(q_a, q_e, q_p (guess, overwritten), qd_a, qd_e, qdd_a, qdd_e, li, ld, params, ne, X, V, A)
 * -> -1, or (index, code): code 1 singular, 2 closure did not converge.
 * params = (a, tol, max_iter, singular_tol).  Newton on Psi = 0 (eqs. 2.86-2.89) from the guess,
 * then qd_p = J qd_i (eq. 2.96) and qdd_p = J qdd_i + gamma (eq. 2.97) at the deformed pose. */
PyObject *elastic_motion(PyObject *self, PyObject *args)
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
