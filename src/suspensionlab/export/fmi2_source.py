"""The FMI 2.0 Co-Simulation interface in C, the same for every FMU this package writes.

`WRAPPER` is ``sources/fmi2_cs.c`` of an exported FMU: every function of the FMI 2.0
common and Co-Simulation API, over a model that ``model.h`` / ``model.c`` describe (its
real variables by value reference, what kind each is, their start values, and three
functions: the outputs, the initial state and one communication step). It declares the
FMI 2.0 types itself (the standard's names and signatures), so the sources build with
nothing but a C99 compiler and libm; with ``-DSUSPENSIONLAB_FMI2_HEADERS`` it includes the
standard's ``fmi2Functions.h`` instead (the tests build it that way against the headers
FMPy ships, so the compiler checks every signature against the standard's).

Behaviour, per the standard's state machine (instantiated → initialization mode → step
mode → terminated; `fmi2Reset` back to instantiated with the start values):

====================================  =================================================
call                                  effect
====================================  =================================================
fmi2Instantiate                       NULL unless the type is Co-Simulation and the GUID
                                      matches; memory through the caller's callbacks
fmi2SetReal                           inputs in any mode but terminated; parameters
                                      (variability fixed) before initialization ends;
                                      outputs never
fmi2GetReal                           from initialization mode on; outputs are computed
                                      from the current inputs, parameters and state when
                                      asked (direct feedthrough)
fmi2ExitInitializationMode            checks inputs and parameters (fmi2Error naming the
                                      variable and what is allowed), sets the state
fmi2DoStep(t, h)                      t must be the current time; advances the state
                                      over [t, t + h] with the inputs held
fmi2Get/SetFMUstate, (de)serialize    supported: a copy of every value and the state
Integer, Boolean, String access       fmi2OK for zero variables (there are none)
input/output derivatives, cancel,     fmi2Error: not supported (canInterpolateInputs,
directional derivatives               maxOutputDerivativeOrder 0, synchronous)
====================================  =================================================

Errors are logged through the caller's logger whether logging is on or not; the
categories are ``logStatusError`` and ``logAll``.
"""

from __future__ import annotations

WRAPPER_NAME = "fmi2_cs.c"
"""File name of `WRAPPER` in the FMU's sources/."""

WRAPPER = r"""/*
 * fmi2_cs.c: the FMI 2.0 Co-Simulation interface of a suspensionlab FMU. Generated file.
 * The model is in model.h and model.c; this file is the same in every FMU.
 * Build (every .c file of sources/, from the FMU's top folder):
 *     cc -std=c99 -O2 -shared -fPIC -fvisibility=hidden -Isources sources/ *.c -lm -o ID.so
 * (without the space in "sources/ *.c"; ID is the modelIdentifier).
 */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

#ifdef SUSPENSIONLAB_FMI2_HEADERS
#include "fmi2Functions.h"
#define SL_EXPORT FMI2_Export
#else
/* The FMI 2.0 types (fmi2TypesPlatform.h, fmi2FunctionTypes.h), declared here. */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
#define fmi2True 1
#define fmi2False 0
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum {
    fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated
} fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status,
                                   fmi2String, fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
    const fmi2CallbackLogger logger;
    const fmi2CallbackAllocateMemory allocateMemory;
    const fmi2CallbackFreeMemory freeMemory;
    const fmi2StepFinished stepFinished;
    const fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;
#if defined _WIN32 || defined __CYGWIN__
#define SL_EXPORT __declspec(dllexport)
#elif defined __GNUC__ && __GNUC__ >= 4
#define SL_EXPORT __attribute__((visibility("default")))
#else
#define SL_EXPORT
#endif
#endif

enum { MODE_INSTANTIATED, MODE_INITIALIZATION, MODE_STEP, MODE_TERMINATED, MODE_ERROR };
static const char *const MODE_NAMES[] = {"instantiated", "in initialization mode",
                                         "in step mode", "terminated", "in the error state"};
#define SNAPSHOT_MAGIC 0x534c464dUL   /* "SLFM" */

typedef struct {
    unsigned long magic;
    unsigned long n_real;
    int mode;
    int dirty;
    double time;
    double r[MODEL_N_REAL];
    double x[MODEL_N_STATE_ALLOC];
} Snapshot;

typedef struct {
    char *name;
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocate;
    fmi2CallbackFreeMemory release;
    fmi2ComponentEnvironment environment;
    int logging_on;
    Snapshot s;                 /* everything a saved FMU state holds */
} Instance;

static void emit(const Instance *in, fmi2Status status, const char *category,
                 const char *fmt, ...)
{
    char message[512];
    va_list ap;
    if (in == NULL || in->logger == NULL) return;
    if (status < fmi2Error && !in->logging_on) return;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    in->logger(in->environment, in->name, status, category, message);
}

#define FAIL(in, ...) (emit((in), fmi2Error, "logStatusError", __VA_ARGS__), fmi2Error)

static fmi2Status allowed(Instance *in, const char *function, int modes)
{
    if (in == NULL) return fmi2Error;
    if (modes & (1 << in->s.mode)) return fmi2OK;
    return FAIL(in, "%s: not allowed when the FMU is %s", function, MODE_NAMES[in->s.mode]);
}
#define M(mode) (1 << (mode))
#define ANY_MODE (M(MODE_INSTANTIATED) | M(MODE_INITIALIZATION) | M(MODE_STEP) \
                  | M(MODE_TERMINATED) | M(MODE_ERROR))
#define AFTER_INSTANTIATION (M(MODE_INITIALIZATION) | M(MODE_STEP) | M(MODE_TERMINATED) \
                             | M(MODE_ERROR))

static void reset_values(Instance *in)
{
    in->s.magic = SNAPSHOT_MAGIC;
    in->s.n_real = MODEL_N_REAL;
    in->s.mode = MODE_INSTANTIATED;
    in->s.dirty = 1;
    in->s.time = 0.0;
    memcpy(in->s.r, model_start, sizeof in->s.r);
    memset(in->s.x, 0, sizeof in->s.x);
}

/* Outputs from the current inputs, parameters and state; fmi2Error names a bad value. */
static fmi2Status update(Instance *in, const char *function)
{
    const char *why = "";
    int bad;
    if (!in->s.dirty) return fmi2OK;
    bad = model_outputs(in->s.r, in->s.x, &why);
    if (bad >= 0) {
        in->s.mode = MODE_ERROR;
        return FAIL(in, "%s: %s = %.17g: must be %s", function, model_name[bad],
                    in->s.r[bad], why);
    }
    in->s.dirty = 0;
    return fmi2OK;
}

static fmi2Status check_refs(Instance *in, const char *function,
                             const fmi2ValueReference vr[], size_t nvr)
{
    size_t i;
    if (nvr > 0 && vr == NULL) return FAIL(in, "%s: vr is NULL", function);
    for (i = 0; i < nvr; ++i)
        if (vr[i] >= MODEL_N_REAL)
            return FAIL(in, "%s: value reference %u is not a Real variable (0..%d)", function,
                        vr[i], MODEL_N_REAL - 1);
    return fmi2OK;
}

static fmi2Status no_variables(fmi2Component c, const char *function, size_t nvr)
{
    Instance *in = (Instance *)c;
    if (allowed(in, function, ANY_MODE) != fmi2OK) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    return FAIL(in, "%s: the FMU has no variables of this type", function);
}

static fmi2Status unsupported(fmi2Component c, const char *function)
{
    Instance *in = (Instance *)c;
    if (in == NULL) return fmi2Error;
    return FAIL(in, "%s: not supported by this FMU", function);
}

/* ---- common functions ---------------------------------------------------------------- */

SL_EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }

SL_EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

SL_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn,
                                         size_t nCategories, const fmi2String categories[])
{
    Instance *in = (Instance *)c;
    size_t i;
    if (allowed(in, "fmi2SetDebugLogging", ANY_MODE) != fmi2OK) return fmi2Error;
    for (i = 0; i < nCategories; ++i) {
        if (categories == NULL || categories[i] == NULL
            || (strcmp(categories[i], "logStatusError") != 0
                && strcmp(categories[i], "logAll") != 0))
            return FAIL(in, "fmi2SetDebugLogging: unknown log category (known: "
                        "logStatusError, logAll)");
    }
    in->logging_on = loggingOn != fmi2False;
    return fmi2OK;
}

SL_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                        fmi2String fmuGUID, fmi2String fmuResourceLocation,
                                        const fmi2CallbackFunctions *functions,
                                        fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Instance probe, *in;
    size_t n;
    (void)fmuResourceLocation;
    (void)visible;
    memset(&probe, 0, sizeof probe);
    probe.name = (char *)(instanceName != NULL ? instanceName : "?");
    if (functions != NULL) {
        probe.logger = functions->logger;
        probe.environment = functions->componentEnvironment;
    }
    if (instanceName == NULL || instanceName[0] == '\0') {
        emit(&probe, fmi2Error, "logStatusError", "fmi2Instantiate: instanceName is empty");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        emit(&probe, fmi2Error, "logStatusError",
             "fmi2Instantiate: this FMU is for Co-Simulation only (fmuType = %d)", (int)fmuType);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, MODEL_GUID) != 0) {
        emit(&probe, fmi2Error, "logStatusError", "fmi2Instantiate: GUID %s does not match "
             "the FMU's %s", fmuGUID != NULL ? fmuGUID : "(null)", MODEL_GUID);
        return NULL;
    }
    probe.allocate = functions != NULL && functions->allocateMemory != NULL
        ? functions->allocateMemory : calloc;
    probe.release = functions != NULL && functions->allocateMemory != NULL
        && functions->freeMemory != NULL ? functions->freeMemory : free;
    in = (Instance *)probe.allocate(1, sizeof(Instance));
    n = strlen(instanceName) + 1;
    probe.name = in != NULL ? (char *)probe.allocate(n, 1) : NULL;
    if (in == NULL || probe.name == NULL) {
        if (in != NULL) probe.release(in);
        probe.name = (char *)instanceName;
        emit(&probe, fmi2Error, "logStatusError", "fmi2Instantiate: out of memory");
        return NULL;
    }
    memcpy(probe.name, instanceName, n);
    *in = probe;
    in->logging_on = loggingOn != fmi2False;
    reset_values(in);
    emit(in, fmi2OK, "logAll", "fmi2Instantiate: %s (%s)", MODEL_IDENTIFIER, MODEL_GUID);
    return (fmi2Component)in;
}

SL_EXPORT void fmi2FreeInstance(fmi2Component c)
{
    Instance *in = (Instance *)c;
    fmi2CallbackFreeMemory release;
    if (in == NULL) return;
    release = in->release;
    release(in->name);
    release(in);
}

SL_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                                         fmi2Real tolerance, fmi2Real startTime,
                                         fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *in = (Instance *)c;
    (void)toleranceDefined;
    (void)tolerance;
    if (allowed(in, "fmi2SetupExperiment", M(MODE_INSTANTIATED)) != fmi2OK) return fmi2Error;
    if (!isfinite(startTime))
        return FAIL(in, "fmi2SetupExperiment: startTime = %g: must be finite", startTime);
    if (stopTimeDefined && !(stopTime >= startTime))
        return FAIL(in, "fmi2SetupExperiment: stopTime = %g: must be >= startTime (%g)",
                    stopTime, startTime);
    in->s.time = startTime;
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Instance *in = (Instance *)c;
    if (allowed(in, "fmi2EnterInitializationMode", M(MODE_INSTANTIATED)) != fmi2OK)
        return fmi2Error;
    in->s.mode = MODE_INITIALIZATION;
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *in = (Instance *)c;
    if (allowed(in, "fmi2ExitInitializationMode", M(MODE_INITIALIZATION)) != fmi2OK)
        return fmi2Error;
    model_initialize(in->s.r, in->s.x);
    in->s.dirty = 1;
    if (update(in, "fmi2ExitInitializationMode") != fmi2OK) return fmi2Error;
    in->s.mode = MODE_STEP;
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2Terminate(fmi2Component c)
{
    Instance *in = (Instance *)c;
    if (allowed(in, "fmi2Terminate", M(MODE_STEP) | M(MODE_ERROR)) != fmi2OK) return fmi2Error;
    in->s.mode = MODE_TERMINATED;
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *in = (Instance *)c;
    if (allowed(in, "fmi2Reset", ANY_MODE) != fmi2OK) return fmi2Error;
    reset_values(in);
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                 fmi2Real value[])
{
    Instance *in = (Instance *)c;
    size_t i;
    if (allowed(in, "fmi2GetReal", AFTER_INSTANTIATION) != fmi2OK) return fmi2Error;
    if (check_refs(in, "fmi2GetReal", vr, nvr) != fmi2OK) return fmi2Error;
    if (nvr > 0 && value == NULL) return FAIL(in, "fmi2GetReal: value is NULL");
    if (in->s.mode != MODE_ERROR && update(in, "fmi2GetReal") != fmi2OK) return fmi2Error;
    for (i = 0; i < nvr; ++i) value[i] = in->s.r[vr[i]];
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                 const fmi2Real value[])
{
    Instance *in = (Instance *)c;
    size_t i;
    int before_step;
    if (allowed(in, "fmi2SetReal", M(MODE_INSTANTIATED) | M(MODE_INITIALIZATION)
                | M(MODE_STEP)) != fmi2OK) return fmi2Error;
    if (check_refs(in, "fmi2SetReal", vr, nvr) != fmi2OK) return fmi2Error;
    if (nvr > 0 && value == NULL) return FAIL(in, "fmi2SetReal: value is NULL");
    before_step = in->s.mode != MODE_STEP;
    for (i = 0; i < nvr; ++i) {
        int kind = model_kind[vr[i]];
        if (kind == MODEL_OUTPUT)
            return FAIL(in, "fmi2SetReal: %s is an output; it cannot be set", model_name[vr[i]]);
        if (kind == MODEL_PARAMETER && !before_step)
            return FAIL(in, "fmi2SetReal: %s is a fixed parameter; set it before "
                        "fmi2ExitInitializationMode", model_name[vr[i]]);
    }
    for (i = 0; i < nvr; ++i) in->s.r[vr[i]] = value[i];
    if (nvr > 0) in->s.dirty = 1;
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[],
                                    size_t nvr, fmi2Integer value[])
{
    (void)vr;
    (void)value;
    return no_variables(c, "fmi2GetInteger", nvr);
}

SL_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[],
                                    size_t nvr, fmi2Boolean value[])
{
    (void)vr;
    (void)value;
    return no_variables(c, "fmi2GetBoolean", nvr);
}

SL_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[],
                                   size_t nvr, fmi2String value[])
{
    (void)vr;
    (void)value;
    return no_variables(c, "fmi2GetString", nvr);
}

SL_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[],
                                    size_t nvr, const fmi2Integer value[])
{
    (void)vr;
    (void)value;
    return no_variables(c, "fmi2SetInteger", nvr);
}

SL_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[],
                                    size_t nvr, const fmi2Boolean value[])
{
    (void)vr;
    (void)value;
    return no_variables(c, "fmi2SetBoolean", nvr);
}

SL_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[],
                                   size_t nvr, const fmi2String value[])
{
    (void)vr;
    (void)value;
    return no_variables(c, "fmi2SetString", nvr);
}

/* ---- FMU state: a Snapshot, allocated with the caller's memory functions -------------- */

SL_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *in = (Instance *)c;
    Snapshot *s;
    if (allowed(in, "fmi2GetFMUstate", ANY_MODE) != fmi2OK) return fmi2Error;
    if (FMUstate == NULL) return FAIL(in, "fmi2GetFMUstate: FMUstate is NULL");
    s = (Snapshot *)*FMUstate;
    if (s == NULL) {
        s = (Snapshot *)in->allocate(1, sizeof(Snapshot));
        if (s == NULL) return FAIL(in, "fmi2GetFMUstate: out of memory");
        *FMUstate = s;
    }
    *s = in->s;
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    Instance *in = (Instance *)c;
    const Snapshot *s = (const Snapshot *)FMUstate;
    if (allowed(in, "fmi2SetFMUstate", ANY_MODE) != fmi2OK) return fmi2Error;
    if (s == NULL || s->magic != SNAPSHOT_MAGIC || s->n_real != MODEL_N_REAL)
        return FAIL(in, "fmi2SetFMUstate: not a state of this FMU");
    in->s = *s;
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *in = (Instance *)c;
    if (allowed(in, "fmi2FreeFMUstate", ANY_MODE) != fmi2OK) return fmi2Error;
    if (FMUstate != NULL && *FMUstate != NULL) {
        in->release(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate,
                                                size_t *size)
{
    Instance *in = (Instance *)c;
    (void)FMUstate;
    if (allowed(in, "fmi2SerializedFMUstateSize", ANY_MODE) != fmi2OK) return fmi2Error;
    if (size == NULL) return FAIL(in, "fmi2SerializedFMUstateSize: size is NULL");
    *size = sizeof(Snapshot);
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                           fmi2Byte serializedState[], size_t size)
{
    Instance *in = (Instance *)c;
    const Snapshot *s = (const Snapshot *)FMUstate;
    if (allowed(in, "fmi2SerializeFMUstate", ANY_MODE) != fmi2OK) return fmi2Error;
    if (s == NULL || s->magic != SNAPSHOT_MAGIC || s->n_real != MODEL_N_REAL)
        return FAIL(in, "fmi2SerializeFMUstate: not a state of this FMU");
    if (serializedState == NULL || size < sizeof(Snapshot))
        return FAIL(in, "fmi2SerializeFMUstate: size = %lu: must be %lu", (unsigned long)size,
                    (unsigned long)sizeof(Snapshot));
    memcpy(serializedState, s, sizeof(Snapshot));
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                             size_t size, fmi2FMUstate *FMUstate)
{
    Instance *in = (Instance *)c;
    Snapshot copy, *s;
    if (allowed(in, "fmi2DeSerializeFMUstate", ANY_MODE) != fmi2OK) return fmi2Error;
    if (serializedState == NULL || FMUstate == NULL || size != sizeof(Snapshot))
        return FAIL(in, "fmi2DeSerializeFMUstate: size = %lu: must be %lu",
                    (unsigned long)size, (unsigned long)sizeof(Snapshot));
    memcpy(&copy, serializedState, sizeof copy);
    if (copy.magic != SNAPSHOT_MAGIC || copy.n_real != MODEL_N_REAL)
        return FAIL(in, "fmi2DeSerializeFMUstate: not a state of this FMU");
    s = (Snapshot *)*FMUstate;
    if (s == NULL) {
        s = (Snapshot *)in->allocate(1, sizeof(Snapshot));
        if (s == NULL) return FAIL(in, "fmi2DeSerializeFMUstate: out of memory");
        *FMUstate = s;
    }
    *s = copy;
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c,
                                                  const fmi2ValueReference vUnknown_ref[],
                                                  size_t nUnknown,
                                                  const fmi2ValueReference vKnown_ref[],
                                                  size_t nKnown, const fmi2Real dvKnown[],
                                                  fmi2Real dvUnknown[])
{
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

/* ---- Co-Simulation ------------------------------------------------------------------- */

SL_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                 size_t nvr, const fmi2Integer order[],
                                                 const fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}

SL_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c,
                                                  const fmi2ValueReference vr[], size_t nvr,
                                                  const fmi2Integer order[], fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

SL_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                fmi2Real communicationStepSize,
                                fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *in = (Instance *)c;
    const char *why = "";
    double t = currentCommunicationPoint, h = communicationStepSize;
    int bad;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (allowed(in, "fmi2DoStep", M(MODE_STEP)) != fmi2OK) return fmi2Error;
    if (!(h >= 0.0) || !isfinite(h))
        return FAIL(in, "fmi2DoStep: communicationStepSize = %g: must be >= 0", h);
    if (!(fabs(t - in->s.time) <= 1e-9 * (1.0 + fabs(in->s.time))))
        return FAIL(in, "fmi2DoStep: currentCommunicationPoint = %.17g: must be the FMU's "
                    "time %.17g", t, in->s.time);
    if (update(in, "fmi2DoStep") != fmi2OK) return fmi2Error;
    bad = model_step(in->s.r, in->s.x, t, h, &why);
    if (bad >= 0) {
        in->s.mode = MODE_ERROR;
        return FAIL(in, "fmi2DoStep: %s = %.17g: must be %s", model_name[bad], in->s.r[bad],
                    why);
    }
    in->s.time = t + h;
    if (MODEL_N_STATE > 0) in->s.dirty = 1;
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2CancelStep(fmi2Component c)
{
    return unsupported(c, "fmi2CancelStep");
}

#define STATUS_MODES (M(MODE_STEP) | M(MODE_TERMINATED) | M(MODE_ERROR))

SL_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    Instance *in = (Instance *)c;
    (void)s;
    (void)value;
    if (allowed(in, "fmi2GetStatus", STATUS_MODES) != fmi2OK) return fmi2Error;
    return fmi2Discard;     /* fmi2DoStep is synchronous: no pending status */
}

SL_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s,
                                       fmi2Real *value)
{
    Instance *in = (Instance *)c;
    if (allowed(in, "fmi2GetRealStatus", STATUS_MODES) != fmi2OK) return fmi2Error;
    if (s != fmi2LastSuccessfulTime || value == NULL) return fmi2Discard;
    *value = in->s.time;
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                          fmi2Integer *value)
{
    Instance *in = (Instance *)c;
    (void)s;
    (void)value;
    if (allowed(in, "fmi2GetIntegerStatus", STATUS_MODES) != fmi2OK) return fmi2Error;
    return fmi2Discard;
}

SL_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                          fmi2Boolean *value)
{
    Instance *in = (Instance *)c;
    if (allowed(in, "fmi2GetBooleanStatus", STATUS_MODES) != fmi2OK) return fmi2Error;
    if (s != fmi2Terminated || value == NULL) return fmi2Discard;
    *value = fmi2False;     /* the FMU never asks to end the simulation */
    return fmi2OK;
}

SL_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                                         fmi2String *value)
{
    Instance *in = (Instance *)c;
    (void)s;
    (void)value;
    if (allowed(in, "fmi2GetStringStatus", STATUS_MODES) != fmi2OK) return fmi2Error;
    return fmi2Discard;
}
"""
