/* FMI 2.0 Model Exchange and Co-Simulation of a linear motoride ride model.
 *
 * Written by motoride (motoride export MODEL --to fmu): the FMI 2.0 functions over the
 * model of fmu_core.h (its variables, its derivatives and outputs, its exact step). */

#include <stdarg.h>

#include "fmi2Functions.h"
#define MR_INPUT_SLOPES 1 /* fmi2SetRealInputDerivatives */
#include "fmu_core.h"

typedef struct {
    fmi2CallbackFunctions functions;
    char name[256];
    int logging;
    Model model;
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

/* fmi2OK when ok, else fmi2Error with the model's reason in the log. */
static fmi2Status done(Instance *c, int ok) {
    if (ok) return fmi2OK;
    say(c, fmi2Error, "%s: %s", c->name, c->model.why);
    return fmi2Error;
}

static fmi2Status refuse(Instance *c, const char *why) {
    say(c, fmi2Error, "%s: %s", c->name, why);
    return fmi2Error;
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
    (void)type, (void)location, (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) return NULL;
    c = functions->allocateMemory(1, sizeof(Instance));
    if (!c) return NULL;
    memset(c, 0, sizeof *c);
    c->functions = *functions;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "");
    c->logging = logging;
    if (!guid || strcmp(guid, MR_GUID) != 0) {
        say(c, fmi2Error, "guid %s is not this FMU's (%s)", guid ? guid : "(none)", MR_GUID);
        functions->freeMemory(c);
        return NULL;
    }
    mr_reset(&c->model);
    return c;
}

void fmi2FreeInstance(fmi2Component c) {
    if (c) ((Instance *)c)->functions.freeMemory(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    ((Instance *)c)->model.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    (void)c;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *s = c;
    mr_start_run(&s->model);
    if (!mr_refresh(&s->model)) return done(s, 0);
    s->model.running = 1;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ((Instance *)c)->model.running = 0;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    mr_reset(&((Instance *)c)->model);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Instance *s = c;
    size_t i;
    for (i = 0; i < n; i++)
        if (!mr_get(&s->model, vr[i], &value[i])) return done(s, 0);
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
    Instance *s = c;
    size_t i;
    for (i = 0; i < n; i++)
        if (!mr_set(&s->model, vr[i], value[i])) return done(s, 0);
    return fmi2OK;
}

#define NO_VALUES(Type, type)                                                                     \
    fmi2Status fmi2Get##Type(fmi2Component c, const fmi2ValueReference vr[], size_t n,            \
                             type value[]) {                                                      \
        (void)vr, (void)value;                                                                    \
        return n ? refuse(c, "this FMU has no " #Type " variables") : fmi2OK;                     \
    }                                                                                             \
    fmi2Status fmi2Set##Type(fmi2Component c, const fmi2ValueReference vr[], size_t n,            \
                             const type value[]) {                                                \
        (void)vr, (void)value;                                                                    \
        return n ? refuse(c, "this FMU has no " #Type " variables") : fmi2OK;                     \
    }
NO_VALUES(Integer, fmi2Integer)
NO_VALUES(Boolean, fmi2Boolean)
NO_VALUES(String, fmi2String)

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)state;
    return refuse(c, "it cannot get its state (canGetAndSetFMUstate is false)");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    (void)state;
    return refuse(c, "it cannot set its state (canGetAndSetFMUstate is false)");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)state;
    return refuse(c, "it has no states to free (canGetAndSetFMUstate is false)");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state, (void)size;
    return refuse(c, "it cannot serialize its state");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte data[], size_t n) {
    (void)state, (void)data, (void)n;
    return refuse(c, "it cannot serialize its state");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte data[], size_t n,
                                   fmi2FMUstate *state) {
    (void)state, (void)data, (void)n;
    return refuse(c, "it cannot serialize its state");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[]) {
    (void)u, (void)nu, (void)z, (void)nz, (void)dv, (void)dz;
    return refuse(c, "it provides no directional derivatives");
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
    ((Instance *)c)->model.time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    Instance *s = c;
    if (n != MR_NX) return refuse(s, "wrong number of continuous states");
    memcpy(s->model.x, x, sizeof s->model.x);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n) {
    Instance *s = c;
    size_t k;
    if (n != MR_NX) return refuse(s, "wrong number of state derivatives");
    if (!mr_refresh(&s->model)) return done(s, 0);
    for (k = 0; k < n; k++) dx[k] = mr_derivative(&s->model, (int)k);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real indicators[], size_t n) {
    (void)indicators;
    return n ? refuse(c, "it has no event indicators") : fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    Instance *s = c;
    if (n != MR_NX) return refuse(s, "wrong number of continuous states");
    memcpy(x, s->model.x, sizeof s->model.x);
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
    for (i = 0; i < n; i++)
        if (!mr_set_slope(&s->model, vr[i], order[i], value[i])) return done(s, 0);
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)order, (void)value;
    return n ? refuse(c, "it provides no output derivatives") : fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    (void)noSetPrior;
    return done(c, mr_step(&((Instance *)c)->model, t, h));
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return refuse(c, "it steps at once: there is no step to cancel");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Status *value) {
    (void)c, (void)kind;
    *value = fmi2OK;
    return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real *value) {
    if (kind == fmi2LastSuccessfulTime) {
        *value = ((Instance *)c)->model.time;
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
