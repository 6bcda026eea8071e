/* FMI 2.0 Model Exchange and Co-Simulation of a linear motoride ride model.
 *
 * Written by motoride (motoride export MODEL --to fmu); the model's own numbers come from
 * "model.h" beside this file, which defines
 *
 *   MR_NP, MR_NX, MR_NU, MR_NY, MR_NS   parameters, states x = (q, q'), inputs U = (u, u'),
 *                                       outputs y, static loads
 *   MR_GUID                             the guid of modelDescription.xml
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
 * Co-Simulation steps exactly for inputs linear over the step (first-order hold: the value
 * set at the step's start and its slope: the derivative fmi2SetRealInputDerivatives gave,
 * else for a road height the road's rate input, else 0; so a sampled road, linear between
 * samples at the communication points with its rates the slopes ahead, is exact):
 * x(t + h) = Phi x + G0 U + G1 U', with [[Phi, G0, G1], [0, I, hI], [0, 0, I]] the matrix
 * exponential of h [[A, B, 0], [0, 0, I], [0, 0, 0]] (scaling and squaring of a degree-13
 * Pade approximant), worked out again only when a parameter or the step changes. */

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

#define NA (MR_NX + 2 * MR_NU)
#define VR_INPUT MR_NP
#define VR_STATE (VR_INPUT + MR_NU)
#define VR_DERIVATIVE (VR_STATE + MR_NX)
#define VR_OUTPUT (VR_DERIVATIVE + MR_NX)
#define VR_LOAD (VR_OUTPUT + MR_NY)
#define VR_END (VR_LOAD + MR_NS)

typedef enum { INSTANTIATED, INITIALIZATION, RUNNING, TERMINATED, FAILED } Phase;

typedef struct {
    fmi2CallbackFunctions functions;
    char name[256];
    fmi2Type type;
    int logging;
    Phase phase;
    double time;
    double p[MR_NP];
    double x[MR_NX];
    double u[MR_NU];      /* inputs as last set */
    double du[MR_NU];     /* their slopes (Co-Simulation) */
    double tu[MR_NU];     /* the time each was set */
    int given[MR_NU];     /* whether its slope came from fmi2SetRealInputDerivatives */
    int stale;            /* a parameter changed since the matrices were made */
    double A[MR_NX * MR_NX], B[MR_NX * MR_NU];
    double Cy[MR_NY > 0 ? MR_NY * MR_NX : 1], Dy[MR_NY > 0 ? MR_NY * MR_NU : 1];
    double loads[MR_NS > 0 ? MR_NS : 1];
    double h;             /* the step of Phi, G0, G1 (0: none yet) */
    double Phi[MR_NX * MR_NX], G0[MR_NX * MR_NU], G1[MR_NX * MR_NU];
} Instance;

static void say(Instance *c, fmi2Status status, const char *format, ...) {
    char text[1024];
    va_list args;
    if (!c->functions.logger) return;
    if (status == fmi2OK && !c->logging) return;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    c->functions.logger(c->functions.componentEnvironment, c->name, status,
                        status == fmi2OK ? "logAll" : "logStatusError", "%s", text);
}

static fmi2Status fail(Instance *c, const char *format, const char *what) {
    say(c, fmi2Error, format, what);
    return fmi2Error;
}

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

static int check_parameter(Instance *c, int k, double value) {
    int below = mr_lower_open[k] ? !(value > mr_lower[k]) : !(value >= mr_lower[k]);
    int above = mr_upper_open[k] ? !(value < mr_upper[k]) : !(value <= mr_upper[k]);
    if (isfinite(value) && !below && !above) return 1;
    say(c, fmi2Error, "parameter %s = %.17g %s is not allowed: %s", mr_names[k], value,
        mr_units[k], mr_rules[k]);
    return 0;
}

static fmi2Status refresh(Instance *c) {
    int i;
    if (!c->stale) return fmi2OK;
    for (i = 0; i < MR_NP; i++)
        if (!check_parameter(c, i, c->p[i])) return fmi2Error;
    if (mr_matrices(c->p, c->A, c->B, c->Cy, c->Dy, c->loads) != 0)
        return fail(c, "%s: the mass matrix is singular for these parameters", c->name);
    for (i = 0; i < MR_NX * MR_NX; i++)
        if (!isfinite(c->A[i]))
            return fail(c, "%s: the state matrix is not finite for these parameters", c->name);
    c->stale = 0;
    c->h = 0.0;
    return fmi2OK;
}

/* The slope input j moves with from the time it was set until it is set again: the
 * derivative fmi2SetRealInputDerivatives gave (Co-Simulation), else for a road height the
 * road's rate (the input MR_NU / 2 later), else 0.  A master that sets the inputs at every
 * time it asks for derivatives sees them as set; one that sets them only at communication
 * points or events (fmpy's) gets each height held to first order with its rate. */
static double slope(const Instance *c, int j) {
    if (c->given[j]) return c->du[j];
    return j < MR_NU / 2 ? c->u[MR_NU / 2 + j] : 0.0;
}

static double input_at(const Instance *c, int j, double t) {
    return c->u[j] + (t - c->tu[j]) * slope(c, j);
}

static double derivative(const Instance *c, int k) {
    double s = 0.0;
    int j;
    for (j = 0; j < MR_NX; j++) s += c->A[k * MR_NX + j] * c->x[j];
    for (j = 0; j < MR_NU; j++) s += c->B[k * MR_NU + j] * input_at(c, j, c->time);
    return s;
}

static double output(const Instance *c, int k) {
    double s = 0.0;
    int j;
    for (j = 0; j < MR_NX; j++) s += c->Cy[k * MR_NX + j] * c->x[j];
    for (j = 0; j < MR_NU; j++) s += c->Dy[k * MR_NU + j] * input_at(c, j, c->time);
    return s;
}

/* Phi, G0, G1 of step h. */
static fmi2Status discretise(Instance *c, double h) {
    double F[NA * NA], E[NA * NA];
    int i, j;
    if (c->h == h) return fmi2OK;
    memset(F, 0, sizeof F);
    for (i = 0; i < MR_NX; i++) {
        for (j = 0; j < MR_NX; j++) F[i * NA + j] = h * c->A[i * MR_NX + j];
        for (j = 0; j < MR_NU; j++) F[i * NA + MR_NX + j] = h * c->B[i * MR_NU + j];
    }
    for (i = 0; i < MR_NU; i++) F[(MR_NX + i) * NA + MR_NX + MR_NU + i] = h;
    if (!expm(NA, F, E)) return fail(c, "%s: the matrix exponential of a step failed", c->name);
    for (i = 0; i < MR_NX; i++) {
        for (j = 0; j < MR_NX; j++) c->Phi[i * MR_NX + j] = E[i * NA + j];
        for (j = 0; j < MR_NU; j++) {
            c->G0[i * MR_NU + j] = E[i * NA + MR_NX + j];
            c->G1[i * MR_NU + j] = E[i * NA + MR_NX + MR_NU + j];
        }
    }
    c->h = h;
    return fmi2OK;
}

static void reset(Instance *c) {
    int i;
    c->phase = INSTANTIATED;
    c->time = 0.0;
    memcpy(c->p, mr_start, sizeof c->p);
    memset(c->x, 0, sizeof c->x);
    for (i = 0; i < MR_NU; i++) {
        c->u[i] = c->du[i] = c->tu[i] = 0.0;
        c->given[i] = 0;
    }
    c->stale = 1;
    c->h = 0.0;
}

/* ------------------------------------------------------------------ common functions */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)n, (void)cat;
    ((Instance *)c)->logging = on;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean logging) {
    Instance *c;
    (void)location, (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) return NULL;
    c = functions->allocateMemory(1, sizeof(Instance));
    if (!c) return NULL;
    memset(c, 0, sizeof *c);
    c->functions = *functions;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "");
    c->type = type;
    c->logging = logging;
    if (!guid || strcmp(guid, MR_GUID) != 0) {
        say(c, fmi2Error, "guid %s is not this FMU's (%s)", guid ? guid : "(none)", MR_GUID);
        functions->freeMemory(c);
        return NULL;
    }
    reset(c);
    return c;
}

void fmi2FreeInstance(fmi2Component c) {
    if (c) ((Instance *)c)->functions.freeMemory(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    ((Instance *)c)->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ((Instance *)c)->phase = INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *s = c;
    int j;
    for (j = 0; j < MR_NU; j++) s->tu[j] = s->time;
    if (refresh(s) != fmi2OK) {
        s->phase = FAILED;
        return fmi2Error;
    }
    s->phase = RUNNING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ((Instance *)c)->phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    reset(c);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Instance *s = c;
    size_t i;
    if (n && refresh(s) != fmi2OK) return fmi2Error;
    for (i = 0; i < n; i++) {
        fmi2ValueReference r = vr[i];
        if (r < VR_INPUT) value[i] = s->p[r];
        else if (r < VR_STATE) value[i] = input_at(s, (int)(r - VR_INPUT), s->time);
        else if (r < VR_DERIVATIVE) value[i] = s->x[r - VR_STATE];
        else if (r < VR_OUTPUT) value[i] = derivative(s, (int)(r - VR_DERIVATIVE));
        else if (r < VR_LOAD) value[i] = output(s, (int)(r - VR_OUTPUT));
        else if (r < VR_END) value[i] = s->loads[r - VR_LOAD];
        else {
            say(s, fmi2Error, "value reference %u is not a Real of this FMU", (unsigned)r);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
    Instance *s = c;
    size_t i;
    for (i = 0; i < n; i++) {
        fmi2ValueReference r = vr[i];
        if (r < VR_INPUT) {
            if (!check_parameter(s, (int)r, value[i])) return fmi2Error;
            s->p[r] = value[i];
            s->stale = 1;
        } else if (r < VR_STATE) {
            int j = (int)(r - VR_INPUT);
            s->u[j] = value[i];
            s->du[j] = 0.0;
            s->tu[j] = s->time;
            s->given[j] = 0;
        } else if (r < VR_DERIVATIVE && s->phase != RUNNING) {
            s->x[r - VR_STATE] = value[i];
        } else {
            say(s, fmi2Error, "value reference %u cannot be set now: only parameters, inputs, "
                "and states before the run starts", (unsigned)r);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

#define NO_VALUES(Type, type)                                                                     \
    fmi2Status fmi2Get##Type(fmi2Component c, const fmi2ValueReference vr[], size_t n,            \
                             type value[]) {                                                      \
        (void)vr, (void)value;                                                                    \
        return n ? fail(c, "this FMU has no %s variables", #Type) : fmi2OK;                       \
    }                                                                                             \
    fmi2Status fmi2Set##Type(fmi2Component c, const fmi2ValueReference vr[], size_t n,            \
                             const type value[]) {                                                \
        (void)vr, (void)value;                                                                    \
        return n ? fail(c, "this FMU has no %s variables", #Type) : fmi2OK;                       \
    }
NO_VALUES(Integer, fmi2Integer)
NO_VALUES(Boolean, fmi2Boolean)
NO_VALUES(String, fmi2String)

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)state;
    return fail(c, "%s cannot get its state (canGetAndSetFMUstate is false)", "this FMU");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    (void)state;
    return fail(c, "%s cannot set its state (canGetAndSetFMUstate is false)", "this FMU");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)state;
    return fail(c, "%s has no states to free (canGetAndSetFMUstate is false)", "this FMU");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state, (void)size;
    return fail(c, "%s cannot serialize its state", "this FMU");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte data[], size_t n) {
    (void)state, (void)data, (void)n;
    return fail(c, "%s cannot serialize its state", "this FMU");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte data[], size_t n,
                                   fmi2FMUstate *state) {
    (void)state, (void)data, (void)n;
    return fail(c, "%s cannot serialize its state", "this FMU");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[]) {
    (void)u, (void)nu, (void)z, (void)nz, (void)dv, (void)dz;
    return fail(c, "%s provides no directional derivatives", "this FMU");
}

/* ------------------------------------------------------------------ Model Exchange */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    (void)c;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    (void)c;
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    (void)c;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminate) {
    (void)c, (void)noSetFMUStatePriorToCurrentPoint;
    *enterEventMode = fmi2False;
    *terminate = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    ((Instance *)c)->time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    Instance *s = c;
    if (n != MR_NX) return fail(s, "%s: wrong number of continuous states", s->name);
    memcpy(s->x, x, sizeof s->x);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n) {
    Instance *s = c;
    size_t k;
    if (n != MR_NX) return fail(s, "%s: wrong number of state derivatives", s->name);
    if (refresh(s) != fmi2OK) return fmi2Error;
    for (k = 0; k < n; k++) dx[k] = derivative(s, (int)k);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real indicators[], size_t n) {
    (void)indicators;
    return n ? fail(c, "%s has no event indicators", "this FMU") : fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    Instance *s = c;
    if (n != MR_NX) return fail(s, "%s: wrong number of continuous states", s->name);
    memcpy(x, s->x, sizeof s->x);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real nominals[], size_t n) {
    size_t k;
    (void)c;
    for (k = 0; k < n; k++) nominals[k] = 1.0;
    return fmi2OK;
}

/* ------------------------------------------------------------------ Co-Simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    Instance *s = c;
    size_t i;
    for (i = 0; i < n; i++) {
        int j = (int)vr[i] - VR_INPUT;
        if (j < 0 || j >= MR_NU) return fail(s, "%s: input derivatives only of inputs", s->name);
        if (order[i] != 1)
            return fail(s, "%s: inputs are held to first order (derivatives of order 1 only)",
                        s->name);
        s->u[j] = input_at(s, j, s->time);
        s->tu[j] = s->time;
        s->du[j] = value[i];
        s->given[j] = 1;
    }
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)order, (void)value;
    return n ? fail(c, "%s provides no output derivatives", "this FMU") : fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Instance *s = c;
    double x[MR_NX], u0[MR_NU], du[MR_NU];
    int i, j;
    (void)noSetPrior;
    if (s->phase != RUNNING) return fail(s, "%s: fmi2DoStep before the run starts", s->name);
    if (!(h > 0.0)) return fail(s, "%s: the communication step must be > 0", s->name);
    if (fabs(t - s->time) > 1e-9 * (fabs(t) + fabs(h)))
        return fail(s, "%s: fmi2DoStep from a time that is not the FMU's", s->name);
    if (refresh(s) != fmi2OK || discretise(s, h) != fmi2OK) return fmi2Error;
    for (j = 0; j < MR_NU; j++) {
        u0[j] = input_at(s, j, t);
        du[j] = slope(s, j);
    }
    for (i = 0; i < MR_NX; i++) {
        double sum = 0.0;
        for (j = 0; j < MR_NX; j++) sum += s->Phi[i * MR_NX + j] * s->x[j];
        for (j = 0; j < MR_NU; j++)
            sum += s->G0[i * MR_NU + j] * u0[j] + s->G1[i * MR_NU + j] * du[j];
        x[i] = sum;
    }
    memcpy(s->x, x, sizeof x);
    s->time = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return fail(c, "%s steps at once: there is no step to cancel", "this FMU");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Status *value) {
    (void)c, (void)kind;
    *value = fmi2OK;
    return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real *value) {
    Instance *s = c;
    if (kind == fmi2LastSuccessfulTime) {
        *value = s->time;
        return fmi2OK;
    }
    return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Integer *value) {
    (void)c, (void)kind, (void)value;
    return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Boolean *value) {
    (void)c, (void)kind, (void)value;
    return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind kind, fmi2String *value) {
    (void)c, (void)kind, (void)value;
    return fmi2Discard;
}
