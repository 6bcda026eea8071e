/* The model behind an FMU of a linear motoride ride model, whatever the FMI version.
 *
 * Written by motoride (motoride export MODEL --to fmu) and included by the FMI layer
 * (fmi2.c, fmi3.c); the model's own numbers come from "model.h", which defines
 *
 *   MR_NP, MR_NX, MR_NU, MR_NY, MR_NS   parameters, states x = (q, q'), inputs U = (u, u'),
 *                                       outputs y, static loads
 *   MR_GUID                             the guid (instantiation token) of the FMU
 *   mr_start[MR_NP], mr_names[MR_NP], mr_units[MR_NP], mr_lower[MR_NP], mr_upper[MR_NP],
 *   mr_lower_open[MR_NP], mr_upper_open[MR_NP], mr_rules[MR_NP]  each parameter's default,
 *                                       allowed range and its rule in words
 *   int mr_matrices(const double *p, double *A, double *B, double *Cy, double *Dy,
 *                   double *loads)      x' = A x + B U, y = Cy x + Dy U (row major), and the
 *                                       static loads; nonzero when M is singular
 *
 * Value references: parameters 0.., inputs MR_NP.., states, their derivatives, outputs,
 * static loads, in that order.
 *
 * A Co-Simulation step is exact for inputs linear over the step (first-order hold: the
 * value set at the step's start and its slope: the derivative the master gave, else for a
 * road height the road's rate input, else 0; so a sampled road, linear between samples at
 * the communication points with its rates the slopes ahead, is exact):
 * x(t + h) = Phi x + G0 U + G1 U', with [[Phi, G0, G1], [0, I, hI], [0, 0, I]] the matrix
 * exponential of h [[A, B, 0], [0, 0, I], [0, 0, 0]] (scaling and squaring of a degree-13
 * Pade approximant), worked out again only when a parameter or the step changes.
 *
 * A function that fails returns 0 and leaves why it failed, one line, in model->why. */

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

#define NA (MR_NX + 2 * MR_NU)
#define VR_INPUT MR_NP
#define VR_STATE (VR_INPUT + MR_NU)
#define VR_DERIVATIVE (VR_STATE + MR_NX)
#define VR_OUTPUT (VR_DERIVATIVE + MR_NX)
#define VR_LOAD (VR_OUTPUT + MR_NY)
#define VR_END (VR_LOAD + MR_NS)

typedef struct {
    int running;          /* initialised, and not terminated */
    double time;
    double p[MR_NP];
    double x[MR_NX];
    double u[MR_NU];      /* inputs as last set */
    double du[MR_NU];     /* the slopes the master gave */
    double tu[MR_NU];     /* the time each was set */
    int given[MR_NU];     /* whether its slope came from the master */
    int stale;            /* a parameter changed since the matrices were made */
    double A[MR_NX * MR_NX], B[MR_NX * MR_NU];
    double Cy[MR_NY * MR_NX], Dy[MR_NY * MR_NU];
    double loads[MR_NS > 0 ? MR_NS : 1];
    double h;             /* the step of Phi, G0, G1 (0: none yet) */
    double Phi[MR_NX * MR_NX], G0[MR_NX * MR_NU], G1[MR_NX * MR_NU];
    char why[512];
} Model;

/* ------------------------------------------------------------------ small dense algebra */

static void matmul(int n, const double *a, const double *b, double *out) {
    int i, j, k;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double s = 0.0;
            for (k = 0; k < n; k++) s += a[i * n + k] * b[k * n + j];
            out[i * n + j] = s;
        }
}

/* Solve P X = Q in place (Q becomes X) by LU with partial pivoting; 0 when P is singular. */
static int solve(int n, double *P, double *Q) {
    int i, j, k;
    for (k = 0; k < n; k++) {
        int pivot = k;
        for (i = k + 1; i < n; i++)
            if (fabs(P[i * n + k]) > fabs(P[pivot * n + k])) pivot = i;
        if (P[pivot * n + k] == 0.0 || !isfinite(P[pivot * n + k])) return 0;
        if (pivot != k)
            for (j = 0; j < n; j++) {
                double t = P[k * n + j];
                P[k * n + j] = P[pivot * n + j];
                P[pivot * n + j] = t;
                t = Q[k * n + j];
                Q[k * n + j] = Q[pivot * n + j];
                Q[pivot * n + j] = t;
            }
        for (i = k + 1; i < n; i++) {
            double f = P[i * n + k] / P[k * n + k];
            if (f == 0.0) continue;
            for (j = k; j < n; j++) P[i * n + j] -= f * P[k * n + j];
            for (j = 0; j < n; j++) Q[i * n + j] -= f * Q[k * n + j];
        }
    }
    for (k = n - 1; k >= 0; k--)
        for (j = 0; j < n; j++) {
            double s = Q[k * n + j];
            for (i = k + 1; i < n; i++) s -= P[k * n + i] * Q[i * n + j];
            Q[k * n + j] = s / P[k * n + k];
        }
    return 1;
}

/* E = exp(F) of an n x n matrix: the degree-13 Pade approximant of F / 2^s, squared s times,
 * s chosen so that the scaled 1-norm is at most 5.37 (Higham, SIAM J. Matrix Anal. Appl. 26,
 * 2005, where this degree and bound give double precision).  0 on failure. */
static int expm(int n, const double *F, double *E) {
    static const double b[14] = {64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
                                 1187353796428800.0,  129060195264000.0,   10559470521600.0,
                                 670442572800.0,      33522128640.0,       1323241920.0,
                                 40840800.0,          960960.0,            16380.0,
                                 182.0,               1.0};
    size_t bytes = sizeof(double) * (size_t)n * (size_t)n;
    double *X = malloc(bytes), *X2 = malloc(bytes), *X4 = malloc(bytes), *X6 = malloc(bytes);
    double *U = malloc(bytes), *V = malloc(bytes), *T = malloc(bytes);
    double norm = 0.0, scale;
    int i, j, s = 0, ok = 0;
    if (!X || !X2 || !X4 || !X6 || !U || !V || !T) goto done;
    for (j = 0; j < n; j++) {
        double column = 0.0;
        for (i = 0; i < n; i++) column += fabs(F[i * n + j]);
        if (column > norm) norm = column;
    }
    if (!isfinite(norm)) goto done;
    if (norm > 5.371920351148152) s = (int)ceil(log2(norm / 5.371920351148152));
    scale = ldexp(1.0, -s);
    for (i = 0; i < n * n; i++) X[i] = F[i] * scale;
    matmul(n, X, X, X2);
    matmul(n, X2, X2, X4);
    matmul(n, X4, X2, X6);
    /* U = X [X6 (b13 X6 + b11 X4 + b9 X2) + b7 X6 + b5 X4 + b3 X2 + b1 I] */
    for (i = 0; i < n * n; i++) T[i] = b[13] * X6[i] + b[11] * X4[i] + b[9] * X2[i];
    matmul(n, X6, T, U);
    for (i = 0; i < n * n; i++) U[i] += b[7] * X6[i] + b[5] * X4[i] + b[3] * X2[i];
    for (i = 0; i < n; i++) U[i * n + i] += b[1];
    matmul(n, X, U, T);
    memcpy(U, T, bytes);
    /* V = X6 (b12 X6 + b10 X4 + b8 X2) + b6 X6 + b4 X4 + b2 X2 + b0 I */
    for (i = 0; i < n * n; i++) T[i] = b[12] * X6[i] + b[10] * X4[i] + b[8] * X2[i];
    matmul(n, X6, T, V);
    for (i = 0; i < n * n; i++) V[i] += b[6] * X6[i] + b[4] * X4[i] + b[2] * X2[i];
    for (i = 0; i < n; i++) V[i * n + i] += b[0];
    /* (V - U) E = (V + U) */
    for (i = 0; i < n * n; i++) {
        T[i] = V[i] - U[i];
        E[i] = V[i] + U[i];
    }
    if (!solve(n, T, E)) goto done;
    for (; s > 0; s--) {
        matmul(n, E, E, T);
        memcpy(E, T, bytes);
    }
    ok = 1;
    for (i = 0; i < n * n; i++)
        if (!isfinite(E[i])) ok = 0;
done:
    free(X), free(X2), free(X4), free(X6), free(U), free(V), free(T);
    return ok;
}

/* ------------------------------------------------------------------ the model */

static int mr_check_parameter(Model *m, int k, double value) {
    int below = mr_lower_open[k] ? !(value > mr_lower[k]) : !(value >= mr_lower[k]);
    int above = mr_upper_open[k] ? !(value < mr_upper[k]) : !(value <= mr_upper[k]);
    if (isfinite(value) && !below && !above) return 1;
    snprintf(m->why, sizeof m->why, "parameter %s = %.17g %s is not allowed: %s", mr_names[k],
             value, mr_units[k], mr_rules[k]);
    return 0;
}

static int mr_failed(Model *m, const char *why) {
    snprintf(m->why, sizeof m->why, "%s", why);
    return 0;
}

static int mr_refresh(Model *m) {
    int i;
    if (!m->stale) return 1;
    for (i = 0; i < MR_NP; i++)
        if (!mr_check_parameter(m, i, m->p[i])) return 0;
    if (mr_matrices(m->p, m->A, m->B, m->Cy, m->Dy, m->loads) != 0)
        return mr_failed(m, "the mass (or, for the static loads, stiffness) matrix is singular "
                            "for these parameters");
    for (i = 0; i < MR_NX * MR_NX; i++)
        if (!isfinite(m->A[i])) return mr_failed(m, "the state matrix is not finite");
    m->stale = 0;
    m->h = 0.0;
    return 1;
}

/* The slope input j moves with from the time it was set until it is set again: the
 * derivative the master gave, else for a road height the road's rate (the input
 * MR_NU / 2 later), else 0.  A master that sets the inputs at every time it asks for
 * derivatives sees them as set; one that sets them only at communication points or events
 * (fmpy's) gets each height held to first order with its rate. */
static double mr_slope(const Model *m, int j) {
    if (m->given[j]) return m->du[j];
    return j < MR_NU / 2 ? m->u[MR_NU / 2 + j] : 0.0;
}

static double mr_input_at(const Model *m, int j, double t) {
    return m->u[j] + (t - m->tu[j]) * mr_slope(m, j);
}

static double mr_derivative(const Model *m, int k) {
    double s = 0.0;
    int j;
    for (j = 0; j < MR_NX; j++) s += m->A[k * MR_NX + j] * m->x[j];
    for (j = 0; j < MR_NU; j++) s += m->B[k * MR_NU + j] * mr_input_at(m, j, m->time);
    return s;
}

static double mr_output(const Model *m, int k) {
    double s = 0.0;
    int j;
    for (j = 0; j < MR_NX; j++) s += m->Cy[k * MR_NX + j] * m->x[j];
    for (j = 0; j < MR_NU; j++) s += m->Dy[k * MR_NU + j] * mr_input_at(m, j, m->time);
    return s;
}

static void mr_reset(Model *m) {
    memset(m, 0, sizeof *m);
    memcpy(m->p, mr_start, sizeof m->p);
    m->stale = 1;
}

static void mr_start_run(Model *m) {
    int j;
    for (j = 0; j < MR_NU; j++) m->tu[j] = m->time;
}

/* The value of variable vr now. */
static int mr_get(Model *m, unsigned vr, double *value) {
    if (!mr_refresh(m)) return 0;
    if (vr < VR_INPUT) *value = m->p[vr];
    else if (vr < VR_STATE) *value = mr_input_at(m, (int)(vr - VR_INPUT), m->time);
    else if (vr < VR_DERIVATIVE) *value = m->x[vr - VR_STATE];
    else if (vr < VR_OUTPUT) *value = mr_derivative(m, (int)(vr - VR_DERIVATIVE));
    else if (vr < VR_LOAD) *value = mr_output(m, (int)(vr - VR_OUTPUT));
    else if (vr < VR_END) *value = m->loads[vr - VR_LOAD];
    else {
        snprintf(m->why, sizeof m->why, "value reference %u is not a variable of this FMU", vr);
        return 0;
    }
    return 1;
}

/* Set a parameter (checked), an input, or a state before the run starts. */
static int mr_set(Model *m, unsigned vr, double value) {
    if (vr < VR_INPUT) {
        if (!mr_check_parameter(m, (int)vr, value)) return 0;
        m->p[vr] = value;
        m->stale = 1;
    } else if (vr < VR_STATE) {
        int j = (int)(vr - VR_INPUT);
        m->u[j] = value;
        m->du[j] = 0.0;
        m->tu[j] = m->time;
        m->given[j] = 0;
    } else if (vr < VR_DERIVATIVE && !m->running) {
        m->x[vr - VR_STATE] = value;
    } else {
        snprintf(m->why, sizeof m->why, "value reference %u cannot be set now: only "
                 "parameters, inputs, and states before the run starts", vr);
        return 0;
    }
    return 1;
}

#ifdef MR_INPUT_SLOPES
/* The master's slope of input vr (first order only): FMI 2.0's input derivatives. */
static int mr_set_slope(Model *m, unsigned vr, int order, double value) {
    int j = (int)vr - VR_INPUT;
    if (j < 0 || j >= MR_NU) return mr_failed(m, "input derivatives are of inputs only");
    if (order != 1) return mr_failed(m, "inputs are held to first order: derivatives of order 1 only");
    m->u[j] = mr_input_at(m, j, m->time);
    m->tu[j] = m->time;
    m->du[j] = value;
    m->given[j] = 1;
    return 1;
}
#endif

/* Phi, G0, G1 of step h. */
static int mr_discretise(Model *m, double h) {
    double F[NA * NA], E[NA * NA];
    int i, j;
    if (m->h == h) return 1;
    memset(F, 0, sizeof F);
    for (i = 0; i < MR_NX; i++) {
        for (j = 0; j < MR_NX; j++) F[i * NA + j] = h * m->A[i * MR_NX + j];
        for (j = 0; j < MR_NU; j++) F[i * NA + MR_NX + j] = h * m->B[i * MR_NU + j];
    }
    for (i = 0; i < MR_NU; i++) F[(MR_NX + i) * NA + MR_NX + MR_NU + i] = h;
    if (!expm(NA, F, E)) return mr_failed(m, "the matrix exponential of a step failed");
    for (i = 0; i < MR_NX; i++) {
        for (j = 0; j < MR_NX; j++) m->Phi[i * MR_NX + j] = E[i * NA + j];
        for (j = 0; j < MR_NU; j++) {
            m->G0[i * MR_NU + j] = E[i * NA + MR_NX + j];
            m->G1[i * MR_NU + j] = E[i * NA + MR_NX + MR_NU + j];
        }
    }
    m->h = h;
    return 1;
}

/* One exact step from t to t + h. */
static int mr_step(Model *m, double t, double h) {
    double x[MR_NX], u0[MR_NU], du[MR_NU];
    int i, j;
    if (!m->running) return mr_failed(m, "a step before the run starts");
    if (!(h > 0.0)) return mr_failed(m, "the communication step must be > 0");
    if (fabs(t - m->time) > 1e-9 * (fabs(t) + fabs(h)))
        return mr_failed(m, "a step from a time that is not the FMU's");
    if (!mr_refresh(m) || !mr_discretise(m, h)) return 0;
    for (j = 0; j < MR_NU; j++) {
        u0[j] = mr_input_at(m, j, t);
        du[j] = mr_slope(m, j);
    }
    for (i = 0; i < MR_NX; i++) {
        double sum = 0.0;
        for (j = 0; j < MR_NX; j++) sum += m->Phi[i * MR_NX + j] * m->x[j];
        for (j = 0; j < MR_NU; j++) sum += m->G0[i * MR_NU + j] * u0[j] + m->G1[i * MR_NU + j] * du[j];
        x[i] = sum;
    }
    memcpy(m->x, x, sizeof x);
    m->time = t + h;
    return 1;
}
