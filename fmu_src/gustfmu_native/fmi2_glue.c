/*
 * FMI 2.0 glue over the shared instance lifecycle (fmi_instance.h) and the generic
 * linear-system core (lti_core.h), as the Reference FMUs keep their fmi2Functions.c apart
 * from the model: model exchange and co-simulation in one binary. This file only
 * translates FMI 2.0's types into the shared calls; which call is allowed when is the
 * table in fmi_instance.c. The model description (written from the gustfmu contract)
 * lists the variables with one value-reference counter for all types, in this order:
 *
 *     Real    0 .. m-1                 inputs u (held over each step in co-simulation,
 *                                      continuous in model exchange)
 *     Real    m .. m+p-1               linear outputs y = C x + D u
 *     Real    m+p .. m+p+nq-1          quadratic outputs q (strain energies)
 *     Real    m+p+nq .. m+p+nq+nr-1    frozen parameters (constants)
 *     Boolean m+p+nq+nr ..             frozen options (constants)
 *     Real    then, with model exchange: the n states x, then their derivatives dx/dt
 *
 * The model file resources/lti_model.txt holds the matrices and the frozen values.
 * Outputs are live: after fmi2SetReal of an input, an output with direct feedthrough
 * returns the new value without a step. A non-finite input or a bad step size makes
 * fmi2DoStep return fmi2Discard and keeps the state; a non-finite input makes
 * fmi2GetDerivatives return fmi2Discard.
 */

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi2_strings.h"
#include "fmi_instance.h"

#define MESSAGE_SIZE 2048
#define INSTANCE(c) Instance *inst = (Instance *)(c); if (inst == NULL) return fmi2Error

/* ------------------------------------------------------------------ logging */
static void emit(const Instance *inst, Status status, const char *category, const char *message)
{   /* The message goes out with '%' doubled: the logger's message is itself a format string,
       and hosts that do not format it (fmpy's ctypes callbacks) see the text. */
    char escaped[2 * MESSAGE_SIZE];
    escape_percent(message, escaped, sizeof escaped);
    ((fmi2CallbackLogger)inst->host.logger)(inst->host.environment, inst->name, (fmi2Status)status, category, escaped);
}

static const char *model_path(const char *location, char *out, size_t size)
{   /* file:///a%20b/resources -> /a b/resources/lti_model.txt (fmi2_strings.h), or why not */
    const char *problem = file_uri_path(location, out, size);
    size_t k;
    if (problem != NULL) return problem;
    k = strlen(out);
    if (k > 0 && out[k - 1] == '/') out[--k] = '\0';
    if (k + sizeof "/lti_model.txt" > size) return "is too long";
    strcat(out, "/lti_model.txt");
    return NULL;
}

/* ------------------------------------------------------------ FMI functions */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[])
{
    INSTANCE(c);
    (void)nCategories; (void)categories;
    return (fmi2Status)instance_set_debug_logging(inst, loggingOn);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Host host;
    char path[4096];
    const char *problem;
    (void)visible;
    if (functions == NULL) return NULL;
    host.version = 2;
    host.environment = functions->componentEnvironment;
    host.logger = (AnyFunction)functions->logger;
    host.emit = emit;
    host.allocate = functions->allocateMemory;
    host.release = functions->freeMemory;
    problem = model_path(fmuResourceLocation, path, sizeof path);
    if (problem != NULL) {  /* no instance yet: the host's logger directly */
        char text[MESSAGE_SIZE], escaped[2 * MESSAGE_SIZE];
        snprintf(text, sizeof text, "fmi2Instantiate: the resource location %s %s",
                 fmuResourceLocation ? fmuResourceLocation : "(null)", problem);
        escape_percent(text, escaped, sizeof escaped);
        if (functions->logger != NULL)
            functions->logger(functions->componentEnvironment, instanceName ? instanceName : "", fmi2Error,
                              "logStatusError", escaped);
        return NULL;
    }
    return instance_new(&host, fmuType == fmi2ModelExchange ? MODEL_EXCHANGE : CO_SIMULATION, instanceName, fmuGUID,
                        path, loggingOn);
}

void fmi2FreeInstance(fmi2Component c) { instance_free((Instance *)c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    INSTANCE(c);
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    return (fmi2Status)instance_setup_experiment(inst, startTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    INSTANCE(c);
    return (fmi2Status)instance_enter_initialization(inst, inst->time); /* the start time of fmi2SetupExperiment */
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) { INSTANCE(c); return (fmi2Status)instance_exit_initialization(inst); }
fmi2Status fmi2Terminate(fmi2Component c) { INSTANCE(c); return (fmi2Status)instance_terminate(inst); }
fmi2Status fmi2Reset(fmi2Component c) { INSTANCE(c); return (fmi2Status)instance_reset(inst); }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    INSTANCE(c);
    return (fmi2Status)instance_get_real(inst, vr, nvr, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    INSTANCE(c);
    return (fmi2Status)instance_set_real(inst, vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    INSTANCE(c);
    return (fmi2Status)instance_get_boolean(inst, vr, nvr, value); /* fmi2Boolean is an int, 1 or 0 */
}

static fmi2Status refuse(fmi2Component c, const char *what, size_t nvr, const fmi2ValueReference vr[])
{
    INSTANCE(c);
    if (nvr == 0) return fmi2OK;
    instance_log(inst, STATUS_ERROR, "%s is not allowed for value reference %u", what, vr[0]);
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
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    INSTANCE(c);
    return (fmi2Status)instance_get_state(inst, state);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    INSTANCE(c);
    return (fmi2Status)instance_set_state(inst, state);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    INSTANCE(c);
    return (fmi2Status)instance_free_state(inst, state);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    INSTANCE(c);
    (void)state;
    return (fmi2Status)instance_serialized_size(inst, size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte serializedState[], size_t size)
{
    INSTANCE(c);
    return (fmi2Status)instance_serialize(inst, state, (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *state)
{
    INSTANCE(c);
    return (fmi2Status)instance_deserialize(inst, (const unsigned char *)serializedState, size, state);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    INSTANCE(c);
    return (fmi2Status)instance_derivative(inst, F_DIRECTIONAL_DERIVATIVE, vUnknown_ref, nUnknown, vKnown_ref, nKnown,
                                           dvKnown, dvUnknown);
}

/* ------------------------------------------------------------ model exchange */
fmi2Status fmi2EnterEventMode(fmi2Component c) { INSTANCE(c); return (fmi2Status)instance_change_mode(inst, F_ENTER_EVENT_MODE); }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo)
{
    Status status;
    INSTANCE(c);
    status = instance_change_mode(inst, F_UPDATE_DISCRETE_STATES);
    if (status == STATUS_OK) { /* no events: nothing changes, no more iterations, no time event */
        eventInfo->newDiscreteStatesNeeded = fmi2False;
        eventInfo->terminateSimulation = fmi2False;
        eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
        eventInfo->valuesOfContinuousStatesChanged = fmi2False;
        eventInfo->nextEventTimeDefined = fmi2False;
        eventInfo->nextEventTime = 0.0;
    }
    return (fmi2Status)status;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    INSTANCE(c);
    return (fmi2Status)instance_change_mode(inst, F_ENTER_CONTINUOUS_TIME_MODE);
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    Status status;
    INSTANCE(c);
    (void)noSetFMUStatePriorToCurrentPoint;
    status = instance_change_mode(inst, F_COMPLETED_INTEGRATOR_STEP);
    if (status == STATUS_OK) {
        *enterEventMode = fmi2False;
        *terminateSimulation = fmi2False;
    }
    return (fmi2Status)status;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { INSTANCE(c); return (fmi2Status)instance_set_time(inst, time); }

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    INSTANCE(c);
    return (fmi2Status)instance_set_continuous_states(inst, x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    INSTANCE(c);
    return (fmi2Status)instance_get_derivatives(inst, derivatives, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    INSTANCE(c);
    (void)eventIndicators;
    return (fmi2Status)instance_get_event_indicators(inst, ni);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    INSTANCE(c);
    return (fmi2Status)instance_get_continuous_states(inst, x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    INSTANCE(c);
    return (fmi2Status)instance_get_nominals(inst, x_nominal, nx);
}

/* ------------------------------------------------------------- co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    INSTANCE(c);
    (void)vr; (void)nvr; (void)order; (void)value;
    return (fmi2Status)instance_refuse(inst, "fmi2SetRealInputDerivatives (the inputs are held over each step)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    INSTANCE(c);
    (void)vr; (void)nvr; (void)order; (void)value;
    return (fmi2Status)instance_refuse(inst, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    INSTANCE(c);
    (void)noSetFMUStatePriorToCurrentPoint;
    return (fmi2Status)instance_do_step(inst, currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    INSTANCE(c);
    return (fmi2Status)instance_refuse(inst, "fmi2CancelStep (steps complete at once)");
}

/* Only the last successful time and the terminated flag are answered; the rest is fmi2Discard. */
static fmi2Status status_query(fmi2Component c, int answered)
{
    INSTANCE(c);
    if (!instance_allowed(inst, F_GET_STATUS)) return fmi2Error;
    return answered ? fmi2OK : fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s; (void)value;
    return status_query(c, 0);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    fmi2Status status = status_query(c, s == fmi2LastSuccessfulTime);
    if (status == fmi2OK) *value = ((Instance *)c)->time;
    return status;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s; (void)value;
    return status_query(c, 0);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    fmi2Status status = status_query(c, s == fmi2Terminated);
    if (status == fmi2OK) *value = ((Instance *)c)->mode == MODE_TERMINATED ? fmi2True : fmi2False;
    return status;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s; (void)value;
    return status_query(c, 0);
}
