/* The compiled parts of adeptsim's simulation engine (see docs/engine.md).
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
 * One extension module, adeptsim.dynamics._engine, compiled from the files of this directory (setup.py):
 * engine.h (shared types, limits, prototypes), linalg.c (LU, Cholesky), newmark.c (1, 4),
 * rigid.c (2), geometry.c (link tables, loop-closure kinematics, 3), stepping.c (5, its servo)
 * and this file (the method table).
 */
#include "engine.h"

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
