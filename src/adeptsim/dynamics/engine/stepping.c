/* 5. direct_step: the direct dynamic model (eq. 2.46) of the linearised formulation (M*, H* of the
 *    undeformed mechanism at (q_a, qd_a), the coefficients of adeptsim.dynamics.idm) integrated by
 *    the implicit Newmark scheme of newmark (average acceleration), with an optional sampled joint
 *    controller evaluated inside the step at its servo instants (adeptsim.dynamics.stepping, whose
 *    numpy implementation of the same stepping is the reference; adeptsim.control builds the gains).
 * It evaluates M*, H* with rigid_mc and rigid_one, the functions rigid_terms loops over.
 */
#include "engine.h"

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
PyObject *direct_step(PyObject *self, PyObject *args)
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
