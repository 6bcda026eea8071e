/* FMI 3.0 Model Exchange and Co-Simulation of a linear motoride ride model.
 *
 * Written by motoride (motoride export MODEL --to fmu): the FMI 3.0 functions over the
 * model of fmu_core.h.  FMI 3.0 has no input derivatives: over a Co-Simulation step each
 * road height moves with its rate input.  The independent variable, time, has the value
 * reference after every other variable's (VR_END). */

#include "fmi3Functions.h"
#include "fmu_core.h"

typedef struct {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
    char name[256];
    int logging;
    Model model;
} Instance;

static void say(Instance *c, fmi3Status status, const char *text) {
    char line[1024];
    if (!c->log || (status == fmi3OK && !c->logging)) return;
    snprintf(line, sizeof line, "%s: %s", c->name, text);
    c->log(c->environment, status, status == fmi3OK ? "logAll" : "logStatusError", line);
}

static fmi3Status done(Instance *c, int ok) {
    if (ok) return fmi3OK;
    say(c, fmi3Error, c->model.why);
    return fmi3Error;
}

static fmi3Status refuse(fmi3Instance c, const char *why) {
    say(c, fmi3Error, why);
    return fmi3Error;
}

static Instance *make(fmi3String name, fmi3String token, fmi3Boolean logging,
                      fmi3InstanceEnvironment environment, fmi3LogMessageCallback log) {
    Instance *c = calloc(1, sizeof(Instance));
    if (!c) return NULL;
    c->environment = environment;
    c->log = log;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "");
    c->logging = logging;
    if (!token || strcmp(token, MR_GUID) != 0) {
        say(c, fmi3Error, "the instantiation token is not this FMU's");
        free(c);
        return NULL;
    }
    mr_reset(&c->model);
    return c;
}

/* ------------------------------------------------------------------ common functions */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) {
    (void)n, (void)cat;
    ((Instance *)c)->logging = on;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources,
                                          fmi3Boolean visible, fmi3Boolean logging,
                                          fmi3InstanceEnvironment environment,
                                          fmi3LogMessageCallback log) {
    (void)resources, (void)visible;
    return make(name, token, logging, environment, log);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources,
                                         fmi3Boolean visible, fmi3Boolean logging,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference required[], size_t nRequired,
                                         fmi3InstanceEnvironment environment,
                                         fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback update) {
    (void)resources, (void)visible, (void)eventModeUsed, (void)earlyReturnAllowed;
    (void)required, (void)nRequired, (void)update;
    return make(name, token, logging, environment, log);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token,
                                               fmi3String resources, fmi3Boolean visible,
                                               fmi3Boolean logging,
                                               fmi3InstanceEnvironment environment,
                                               fmi3LogMessageCallback log,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lock,
                                               fmi3UnlockPreemptionCallback unlock) {
    (void)name, (void)token, (void)resources, (void)visible, (void)logging, (void)environment;
    (void)log, (void)clockUpdate, (void)lock, (void)unlock;
    return NULL; /* no Scheduled Execution */
}

void fmi3FreeInstance(fmi3Instance c) { free(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    ((Instance *)c)->model.time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Instance *s = c;
    mr_start_run(&s->model);
    if (!mr_refresh(&s->model)) return done(s, 0);
    s->model.running = 1;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    (void)c;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance c) {
    ((Instance *)c)->model.running = 0;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance c) {
    mr_reset(&((Instance *)c)->model);
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                          fmi3Float64 values[], size_t nValues) {
    Instance *s = c;
    size_t i;
    if (nValues != n) return refuse(c, "one value per value reference: this FMU has no arrays");
    for (i = 0; i < n; i++) {
        if (vr[i] == VR_END) values[i] = s->model.time;
        else if (!mr_get(&s->model, vr[i], &values[i])) return done(s, 0);
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                          const fmi3Float64 values[], size_t nValues) {
    Instance *s = c;
    size_t i;
    if (nValues != n) return refuse(c, "one value per value reference: this FMU has no arrays");
    for (i = 0; i < n; i++)
        if (!mr_set(&s->model, vr[i], values[i])) return done(s, 0);
    return fmi3OK;
}

#define NO_VALUES(Type, type)                                                                     \
    fmi3Status fmi3Get##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t n,             \
                             type values[], size_t nValues) {                                     \
        (void)vr, (void)values, (void)nValues;                                                    \
        return n ? refuse(c, "this FMU has no " #Type " variables") : fmi3OK;                     \
    }                                                                                             \
    fmi3Status fmi3Set##Type(fmi3Instance c, const fmi3ValueReference vr[], size_t n,             \
                             const type values[], size_t nValues) {                               \
        (void)vr, (void)values, (void)nValues;                                                    \
        return n ? refuse(c, "this FMU has no " #Type " variables") : fmi3OK;                     \
    }
NO_VALUES(Float32, fmi3Float32)
NO_VALUES(Int8, fmi3Int8)
NO_VALUES(UInt8, fmi3UInt8)
NO_VALUES(Int16, fmi3Int16)
NO_VALUES(UInt16, fmi3UInt16)
NO_VALUES(Int32, fmi3Int32)
NO_VALUES(UInt32, fmi3UInt32)
NO_VALUES(Int64, fmi3Int64)
NO_VALUES(UInt64, fmi3UInt64)
NO_VALUES(Boolean, fmi3Boolean)
NO_VALUES(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n, size_t sizes[],
                         fmi3Binary values[], size_t nValues) {
    (void)vr, (void)sizes, (void)values, (void)nValues;
    return n ? refuse(c, "this FMU has no Binary variables") : fmi3OK;
}
fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                         const size_t sizes[], const fmi3Binary values[], size_t nValues) {
    (void)vr, (void)sizes, (void)values, (void)nValues;
    return n ? refuse(c, "this FMU has no Binary variables") : fmi3OK;
}
fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                        fmi3Clock values[]) {
    (void)vr, (void)values;
    return n ? refuse(c, "this FMU has no clocks") : fmi3OK;
}
fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                        const fmi3Clock values[]) {
    (void)vr, (void)values;
    return n ? refuse(c, "this FMU has no clocks") : fmi3OK;
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr, size_t *n) {
    (void)vr, (void)n;
    return refuse(c, "it gives no dependencies (each unknown depends on every known)");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent,
                                       size_t elements[], fmi3ValueReference independents[],
                                       size_t elementsOfIndependents[],
                                       fmi3DependencyKind kinds[], size_t n) {
    (void)dependent, (void)elements, (void)independents, (void)elementsOfIndependents;
    (void)kinds, (void)n;
    return refuse(c, "it gives no dependencies (each unknown depends on every known)");
}

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *state) {
    (void)state;
    return refuse(c, "it cannot get its state (canGetAndSetFMUState is false)");
}
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) {
    (void)state;
    return refuse(c, "it cannot set its state (canGetAndSetFMUState is false)");
}
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *state) {
    (void)state;
    return refuse(c, "it has no states to free (canGetAndSetFMUState is false)");
}
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t *size) {
    (void)state, (void)size;
    return refuse(c, "it cannot serialize its state");
}
fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte data[],
                                 size_t size) {
    (void)state, (void)data, (void)size;
    return refuse(c, "it cannot serialize its state");
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte data[], size_t size,
                                   fmi3FMUState *state) {
    (void)state, (void)data, (void)size;
    return refuse(c, "it cannot serialize its state");
}

#define NO_PARTIALS(Name)                                                                         \
    fmi3Status Name(fmi3Instance c, const fmi3ValueReference unknowns[], size_t nUnknowns,        \
                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],  \
                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {               \
        (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed;    \
        (void)sensitivity, (void)nSensitivity;                                                    \
        return refuse(c, "it provides no partial derivatives");                                   \
    }
NO_PARTIALS(fmi3GetDirectionalDerivative)
NO_PARTIALS(fmi3GetAdjointDerivative)

fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) {
    return refuse(c, "it has no structural parameters");
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) {
    return refuse(c, "it has no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    (void)vr, (void)n, (void)intervals, (void)qualifiers;
    return refuse(c, "this FMU has no clocks");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)vr, (void)n, (void)counters, (void)resolutions, (void)qualifiers;
    return refuse(c, "this FMU has no clocks");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                               fmi3Float64 shifts[]) {
    (void)vr, (void)n, (void)shifts;
    return refuse(c, "this FMU has no clocks");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)vr, (void)n, (void)counters, (void)resolutions;
    return refuse(c, "this FMU has no clocks");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                  const fmi3Float64 intervals[]) {
    (void)vr, (void)n, (void)intervals;
    return refuse(c, "this FMU has no clocks");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr, (void)n, (void)counters, (void)resolutions;
    return refuse(c, "this FMU has no clocks");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                               const fmi3Float64 shifts[]) {
    (void)vr, (void)n, (void)shifts;
    return refuse(c, "this FMU has no clocks");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr, (void)n, (void)counters, (void)resolutions;
    return refuse(c, "this FMU has no clocks");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) {
    (void)c;
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needUpdate,
                                    fmi3Boolean *terminate, fmi3Boolean *nominalsChanged,
                                    fmi3Boolean *valuesChanged, fmi3Boolean *nextDefined,
                                    fmi3Float64 *next) {
    (void)c;
    *needUpdate = *terminate = *nominalsChanged = *valuesChanged = *nextDefined = fmi3False;
    *next = 0.0;
    return fmi3OK;
}

/* ------------------------------------------------------------------ Model Exchange */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    (void)c;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSetPrior,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminate) {
    (void)c, (void)noSetPrior;
    *enterEventMode = *terminate = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time) {
    ((Instance *)c)->model.time = time;
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n) {
    Instance *s = c;
    if (n != MR_NX) return refuse(c, "wrong number of continuous states");
    memcpy(s->model.x, x, sizeof s->model.x);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t n) {
    Instance *s = c;
    size_t k;
    if (n != MR_NX) return refuse(c, "wrong number of state derivatives");
    if (!mr_refresh(&s->model)) return done(s, 0);
    for (k = 0; k < n; k++) dx[k] = mr_derivative(&s->model, (int)k);
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 indicators[], size_t n) {
    (void)indicators;
    return n ? refuse(c, "it has no event indicators") : fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    Instance *s = c;
    if (n != MR_NX) return refuse(c, "wrong number of continuous states");
    memcpy(x, s->model.x, sizeof s->model.x);
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nominals[], size_t n) {
    size_t k;
    (void)c;
    for (k = 0; k < n; k++) nominals[k] = 1.0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) {
    (void)c;
    *n = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) {
    (void)c;
    *n = MR_NX;
    return fmi3OK;
}

/* ------------------------------------------------------------------ Co-Simulation */

fmi3Status fmi3EnterStepMode(fmi3Instance c) {
    (void)c;
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                    const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    (void)vr, (void)orders, (void)values, (void)nValues;
    return n ? refuse(c, "it provides no output derivatives") : fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminate,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *s = c;
    int ok = mr_step(&s->model, t, h);
    (void)noSetPrior;
    *eventHandlingNeeded = *terminate = *earlyReturn = fmi3False;
    *lastSuccessfulTime = s->model.time;
    return done(s, ok);
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clock, fmi3Float64 t) {
    (void)clock, (void)t;
    return refuse(c, "it has no Scheduled Execution");
}
