/* The link tables and the loop-closure kinematics of the five-bar mechanism (closed_loop.py,
 * closure.py): the closure solve, the Jacobian of eq. 2.92, the convective terms of eq. 2.97,
 * the rigid Newton loop closure of direct_step (the legs' frame angles and tip vectors, legs_of,
 * are in engine.h), and
 * 3. elastic_motion: the end-effector motion of the deformed mechanism (loop closure by Newton,
 *    velocity and acceleration by eqs. 2.96-2.97), here with the helpers it calls in its loop. */
#include "engine.h"

/* Link table: li (4, 2) int64 = (k, first elastic coordinate); ld = per link, in the order
 * 11, 12, 21, 22: mass, length, M0 (s*s), dM0 (k*s*s), tip (2*k), phi_int (2*k). */
int parse_links(const long long *li, const double *ld, Py_ssize_t nld, Link *L, int ne)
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

/* J = -A^-1 [C B] (8 x ni, row-major), eq. 2.92. */
void jacobian(const Link *L, const Leg *G, int ni, double *J)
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
void convective(const Link *L, const Leg *G, const double *qda, const double *qde, const double *qdp,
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

/* The loop-closure residual Psi (8) of eqs. 2.86-2.89 at the legs G and the passive
 * coordinates qp (base pins at x = -a, +a); returns its largest |component| (NaN-safe). */
static double closure_residual(const Leg *G, const double *qp, double a, double *res)
{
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
    return err;
}

/* Rigid loop closure (q_e = 0): Newton on Psi = 0 from the guess q_p (overwritten), the iteration
 * of elastic_motion and closed_loop.solve_passive; G (2) the legs at the closed q_p.  0, 1
 * singular, 2 no convergence. */
int close_rigid(const Link *L, double a, const double *qa, double *qp, double tol, int max_iter, double stol,
                       Leg *G)
{
    double res[8], dz[8];
    for (int it = 0; it <= max_iter; it++) {
        legs_of(L, qa, NULL, qp, G);
        double err = closure_residual(G, qp, a, res);
        if (err <= tol) return 0;
        if (it == max_iter) break;
        if (singular(G, stol)) return 1;
        closure_solve(G[0].w, G[1].w, res, dz);
        for (int r = 0; r < 8; r++) qp[r] -= dz[r];
    }
    return 2;
}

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
            double err = closure_residual(G, qp, a, res);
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
