/*
 * FMI 2.0 co-simulation glue over the generic linear-system core (lti_core.h), as the
 * Reference FMUs keep their fmi2Functions.c apart from the model. The model description
 * (written from the gustfmu contract) lists the variables with one value-reference
 * counter for all types, in this order:
 *
 *     Real    0 .. m-1                 inputs u (held over each step)
 *     Real    m .. m+p-1               linear outputs y = C x + D u
 *     Real    m+p .. m+p+nq-1          quadratic outputs q (strain energies)
 *     Real    m+p+nq .. m+p+nq+nr-1    frozen parameters (constants)
 *     Boolean m+p+nq+nr ..             frozen options (constants)
 *
 * The model file resources/lti_model.txt holds the matrices and the frozen values.
 * Outputs are live: after fmi2SetReal of an input, an output with direct feedthrough
 * returns the new value without a step. A non-finite input or a bad step size makes
 * fmi2DoStep return fmi2Discard and keeps the state.
 */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "live_instances.h"
#include "lti_core.h"

#define MESSAGE_SIZE 2048

typedef enum { INSTANTIATED, INITIALIZING, STEPPING, TERMINATED } Mode;

typedef struct {
    fmi2CallbackFunctions cb;
    char *name;
    fmi2Boolean logging;
    LtiSystem sys;
    Mode mode;
    double time;
} Instance;

/* ------------------------------------------------------------------ logging */
static void log_message(Instance *inst, fmi2Status status, const char *category, const char *fmt, ...)
{   /* The message goes out formatted, with '%' doubled: the logger's message is itself a
       format string, and hosts that do not format it (fmpy's ctypes callbacks) see the text. */
    char text[MESSAGE_SIZE], escaped[2 * MESSAGE_SIZE];
    size_t i, k = 0;
    va_list args;
    if (inst == NULL || inst->cb.logger == NULL) return;
    if (status == fmi2OK && !inst->logging) return; /* errors and warnings always reach the host */
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    for (i = 0; text[i] && k + 2 < sizeof escaped; i++) {
        if (text[i] == '%') escaped[k++] = '%';
        escaped[k++] = text[i];
    }
    escaped[k] = '\0';
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, category, escaped);
}

static void resource_path(const char *location, char *out, size_t size)
{   /* file:///a%20b/resources -> /a b/resources/lti_model.txt; file:///C:/x/resources -> C:/x/resources/...
       (RFC 8089: after the authority, a drive letter keeps no leading slash) */
    const char *s = location ? location : "";
    size_t k = 0;
    if (strncmp(s, "file://", 7) == 0) s += 7;
    else if (strncmp(s, "file:", 5) == 0) s += 5;
    if (strncmp(s, "localhost/", 10) == 0) s += 9;
    if (s[0] == '/' && s[1] && s[2] == ':' && ((s[1] >= 'A' && s[1] <= 'Z') || (s[1] >= 'a' && s[1] <= 'z'))) s += 1;
    while (*s && k + 1 < size) {
        if (s[0] == '%' && s[1] && s[2]) {
            char hex[3] = {s[1], s[2], 0};
            out[k++] = (char)strtol(hex, NULL, 16);
            s += 3;
        } else {
            out[k++] = *s++;
        }
    }
    out[k] = '\0';
    if (k > 0 && out[k - 1] == '/') out[--k] = '\0';
    strncat(out, "/lti_model.txt", size - strlen(out) - 1);
}

/* ------------------------------------------------------------ FMI functions */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[])
{
    (void)nCategories; (void)categories;
    ((Instance *)c)->logging = loggingOn;
    return fmi2OK;
}

static void free_instance(Instance *inst)
{
    fmi2CallbackFreeMemory release = inst->cb.freeMemory;
    lti_free(&inst->sys);
    release(inst->name);
    release(inst);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Instance *inst;
    char path[4096];
    const char *problem;
    (void)visible;
    if (functions == NULL || functions->allocateMemory == NULL || functions->freeMemory == NULL) return NULL;
    inst = functions->allocateMemory(1, sizeof(Instance));
    if (inst == NULL) return NULL;
    inst->cb = *functions;
    inst->logging = loggingOn;
    inst->name = functions->allocateMemory(strlen(instanceName ? instanceName : "") + 1, 1);
    if (inst->name) strcpy(inst->name, instanceName ? instanceName : "");
    if (instanceName == NULL) {
        log_message(inst, fmi2Error, "logStatusError", "fmi2Instantiate: the instance name is NULL");
        free_instance(inst);
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        log_message(inst, fmi2Error, "logStatusError", "only co-simulation is supported");
        free_instance(inst);
        return NULL;
    }
    resource_path(fmuResourceLocation, path, sizeof path);
    problem = lti_load(&inst->sys, path, functions->allocateMemory, functions->freeMemory);
    if (problem != NULL) {
        log_message(inst, fmi2Error, "logStatusError", "%s: %s", path, problem);
        free_instance(inst);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, inst->sys.model.token) != 0) {
        log_message(inst, fmi2Error, "logStatusError", "GUID %s does not match the model file's %s",
                    fmuGUID ? fmuGUID : "(null)", inst->sys.model.token);
        free_instance(inst);
        return NULL;
    }
    if (live_add(inst) != 0) {
        log_message(inst, fmi2Error, "logStatusError", "out of memory");
        free_instance(inst);
        return NULL;
    }
    inst->mode = INSTANTIATED;
    log_message(inst, fmi2OK, "logAll", "instantiated: %d states, %d inputs, %d outputs", inst->sys.model.n,
                inst->sys.model.m, inst->sys.model.p + inst->sys.model.nq);
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{   /* a second free, or a pointer that is no live instance, is ignored (live_instances.h) */
    if (c != NULL && live_remove(c)) free_instance((Instance *)c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *inst = (Instance *)c;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (inst->mode != INSTANTIATED) {
        log_message(inst, fmi2Error, "logStatusError", "fmi2SetupExperiment is allowed only after fmi2Instantiate");
        return fmi2Error;
    }
    inst->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (inst->mode != INSTANTIATED) {
        log_message(inst, fmi2Error, "logStatusError", "fmi2EnterInitializationMode is allowed only after fmi2Instantiate");
        return fmi2Error;
    }
    inst->mode = INITIALIZING;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (inst->mode != INITIALIZING) {
        log_message(inst, fmi2Error, "logStatusError", "fmi2ExitInitializationMode is allowed only in initialization mode");
        return fmi2Error;
    }
    inst->mode = STEPPING;
    if (inst->sys.model.warning[0]) log_message(inst, fmi2Warning, "logStatusWarning", "%s", inst->sys.model.warning);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    ((Instance *)c)->mode = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    lti_reset(&inst->sys);
    inst->time = 0.0;
    inst->mode = INSTANTIATED;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    size_t i;
    for (i = 0; i < nvr; i++)
        if (lti_get_real(&inst->sys, vr[i], &value[i]) != 0) {
            log_message(inst, fmi2Error, "logStatusError", "Get Real is not allowed for value reference %u", vr[i]);
            return fmi2Error;
        }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= (unsigned)inst->sys.model.m) {
            log_message(inst, fmi2Error, "logStatusError",
                        "Set Real is not allowed for value reference %u: only the inputs (0 .. %d) can be set; "
                        "parameters are frozen at export (gustfmu export-native --set NAME=VALUE)",
                        vr[i], inst->sys.model.m - 1);
            return fmi2Error;
        }
    }
    for (i = 0; i < nvr; i++) lti_set_input(&inst->sys, vr[i], value[i]);
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    Instance *inst = (Instance *)c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        int b;
        if (lti_get_boolean(&inst->sys, vr[i], &b) != 0) {
            log_message(inst, fmi2Error, "logStatusError", "Get Boolean is not allowed for value reference %u", vr[i]);
            return fmi2Error;
        }
        value[i] = b ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

static fmi2Status refuse(fmi2Component c, const char *what, size_t nvr, const fmi2ValueReference vr[])
{
    if (nvr == 0) return fmi2OK;
    log_message((Instance *)c, fmi2Error, "logStatusError", "%s is not allowed for value reference %u", what, vr[0]);
    return fmi2Error;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    (void)value;
    return refuse(c, "Set Boolean (the options are frozen at export)", nvr, vr);
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    (void)value;
    return refuse(c, "Get Integer", nvr, vr);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    (void)value;
    return refuse(c, "Set Integer", nvr, vr);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    (void)value;
    return refuse(c, "Get String", nvr, vr);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    (void)value;
    return refuse(c, "Set String", nvr, vr);
}

/* --------------------------------------------------------------------- state */
/* an FMU state is a snapshot of the core's (lti_save), allocated by the host's callbacks */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    Instance *inst = (Instance *)c;
    double *s = (*state != NULL) ? (double *)*state : inst->cb.allocateMemory(lti_snapshot_size(&inst->sys), sizeof(double));
    if (s == NULL) return fmi2Error;
    lti_save(&inst->sys, inst->time, (int)inst->mode, s);
    *state = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    Instance *inst = (Instance *)c;
    int mode;
    if (state == NULL) return fmi2Error;
    lti_restore(&inst->sys, (const double *)state, &inst->time, &mode);
    inst->mode = (Mode)mode;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    if (state != NULL && *state != NULL) {
        ((Instance *)c)->cb.freeMemory(*state);
        *state = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    (void)state;
    *size = lti_serialized_size(&((Instance *)c)->sys);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte serializedState[], size_t size)
{
    Instance *inst = (Instance *)c;
    if (state == NULL || size < lti_serialized_size(&inst->sys)) {
        log_message(inst, fmi2Error, "logStatusError", "serialisation buffer of %lu bytes is too small", (unsigned long)size);
        return fmi2Error;
    }
    lti_serialize(&inst->sys, (const double *)state, (unsigned char *)serializedState);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *state)
{
    Instance *inst = (Instance *)c;
    size_t doubles = lti_snapshot_size(&inst->sys);
    double *s = (*state != NULL) ? (double *)*state : inst->cb.allocateMemory(doubles, sizeof(double));
    int problem;
    if (s == NULL) return fmi2Error;
    problem = lti_deserialize(&inst->sys, (const unsigned char *)serializedState, size, s);
    if (problem != 0) {
        if (*state == NULL) inst->cb.freeMemory(s);
        log_message(inst, fmi2Error, "logStatusError", problem == -1 ? "serialised state has %lu bytes, expected %lu"
                    : "serialised state of %lu bytes belongs to another model (expected %lu bytes of this one)",
                    (unsigned long)size, (unsigned long)lti_serialized_size(&inst->sys));
        return fmi2Error;
    }
    *state = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    log_message((Instance *)c, fmi2Error, "logStatusError", "fmi2GetDirectionalDerivative is not supported");
    return fmi2Error;
}

/* ------------------------------------------------------------- co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    log_message((Instance *)c, fmi2Error, "logStatusError", "the inputs are held over each step: input derivatives are not supported");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    log_message((Instance *)c, fmi2Error, "logStatusError", "output derivatives are not supported");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *inst = (Instance *)c;
    double h = communicationStepSize;
    int bad;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (inst->mode != STEPPING) {
        log_message(inst, fmi2Error, "logStatusError", "fmi2DoStep is allowed only after fmi2ExitInitializationMode");
        return fmi2Error;
    }
    bad = lti_bad_input(&inst->sys);
    if (bad >= 0) {
        log_message(inst, fmi2Discard, "logStatusDiscard",
                    "input %s = %g at t = %.17g s is not finite: step discarded, state kept",
                    inst->sys.model.input_names[bad], inst->sys.u[bad], currentCommunicationPoint);
        return fmi2Discard;
    }
    if (!(h > 0.0 && h <= LTI_MAX_STEP)) { /* NaN too */
        log_message(inst, fmi2Discard, "logStatusDiscard", "communication step size %g at t = %g s must be > 0 and "
                    "at most %g s", h, currentCommunicationPoint, LTI_MAX_STEP);
        return fmi2Discard;
    }
    if (lti_step(&inst->sys, h) != 0) {
        log_message(inst, fmi2Discard, "logStatusDiscard", "communication step size %g at t = %g s is too long: its "
                    "state transition is not finite; step discarded, state kept", h, currentCommunicationPoint);
        return fmi2Discard;
    }
    inst->time = currentCommunicationPoint + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    log_message((Instance *)c, fmi2Error, "logStatusError", "fmi2CancelStep is not supported (steps complete at once)");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)c; (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = ((Instance *)c)->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)c; (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (s != fmi2Terminated) return fmi2Discard;
    *value = ((Instance *)c)->mode == TERMINATED ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)c; (void)s; (void)value;
    return fmi2Discard;
}
