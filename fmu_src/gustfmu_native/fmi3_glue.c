/*
 * FMI 3.0 co-simulation glue over the generic linear-system core (lti_core.h), beside the
 * FMI 2.0 glue and sharing the core unchanged. The model description (written from the
 * gustfmu contract) lists Float64 and Boolean variables with the value-reference layout of
 * lti_core.h, and the independent variable `time` at the first value reference past it.
 *
 * Outputs are live: after fmi3SetFloat64 of an input, an output with direct feedthrough
 * returns the new value without a step. A non-finite input or a bad step size makes
 * fmi3DoStep return fmi3Discard with lastSuccessfulTime at the current point, and keeps
 * the state. Model exchange and scheduled execution are not supported: their entry
 * points exist (the standard requires them) and refuse.
 */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "live_instances.h"
#include "lti_core.h"

#define MESSAGE_SIZE 2048

typedef enum { INSTANTIATED, INITIALIZING, STEPPING, TERMINATED } Mode;

typedef struct {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback logger;
    fmi3Boolean logging;
    LtiSystem sys;
    Mode mode;
    double time;
} Instance;

static void log_message(Instance *inst, fmi3Status status, const char *category, const char *fmt, ...)
{
    char text[MESSAGE_SIZE];
    va_list args;
    if (inst == NULL || inst->logger == NULL) return;
    if (status == fmi3OK && !inst->logging) return; /* errors and warnings always reach the host */
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    inst->logger(inst->environment, status, category, text);
}

static unsigned time_reference(const Instance *inst) { return lti_variable_count(&inst->sys); }

/* ------------------------------------------------------- instance lifecycle */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories, const fmi3String categories[])
{
    (void)nCategories; (void)categories;
    ((Instance *)instance)->logging = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    Instance *inst;
    char path[4096];
    const char *problem;
    size_t len;
    (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    inst = calloc(1, sizeof(Instance));
    if (inst == NULL) return NULL;
    inst->environment = instanceEnvironment;
    inst->logger = logMessage;
    inst->logging = loggingOn;
    if (instanceName == NULL) {
        log_message(inst, fmi3Error, "logStatusError", "fmi3InstantiateCoSimulation: the instance name is NULL");
        free(inst);
        return NULL;
    }
    if (eventModeUsed) {
        log_message(inst, fmi3Error, "logStatusError", "event mode is not supported (the FMU has no events)");
        free(inst);
        return NULL;
    }
    /* the resource path is a native path with a trailing separator (FMI 3.0, 2.3.1) */
    snprintf(path, sizeof path, "%s", resourcePath ? resourcePath : "");
    len = strlen(path);
    if (len > 0 && path[len - 1] != '/' && path[len - 1] != '\\') strncat(path, "/", sizeof path - len - 1);
    strncat(path, "lti_model.txt", sizeof path - strlen(path) - 1);
    problem = lti_load(&inst->sys, path, calloc, free);
    if (problem != NULL) {
        log_message(inst, fmi3Error, "logStatusError", "%s: %s", path, problem);
        free(inst);
        return NULL;
    }
    if (instantiationToken == NULL || strcmp(instantiationToken, inst->sys.model.token) != 0) {
        log_message(inst, fmi3Error, "logStatusError", "instantiation token %s does not match the model file's %s",
                    instantiationToken ? instantiationToken : "(null)", inst->sys.model.token);
        lti_free(&inst->sys);
        free(inst);
        return NULL;
    }
    if (live_add(inst) != 0) {
        log_message(inst, fmi3Error, "logStatusError", "out of memory");
        lti_free(&inst->sys);
        free(inst);
        return NULL;
    }
    inst->mode = INSTANTIATED;
    return inst;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                          fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "only co-simulation is supported");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                               fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "only co-simulation is supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL || !live_remove(inst)) return; /* a second free is ignored (live_instances.h) */
    lti_free(&inst->sys);
    free(inst);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    Instance *inst = (Instance *)instance;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (inst->mode != INSTANTIATED) {
        log_message(inst, fmi3Error, "logStatusError", "fmi3EnterInitializationMode is allowed only after instantiation");
        return fmi3Error;
    }
    inst->time = startTime;
    inst->mode = INITIALIZING;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    Instance *inst = (Instance *)instance;
    if (inst->mode != INITIALIZING) {
        log_message(inst, fmi3Error, "logStatusError", "fmi3ExitInitializationMode is allowed only in initialization mode");
        return fmi3Error;
    }
    inst->mode = STEPPING;
    if (inst->sys.model.warning[0]) log_message(inst, fmi3Warning, "logStatusWarning", "%s", inst->sys.model.warning);
    return fmi3OK;
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    (void)instance; /* there is no event mode: the FMU is in step mode after initialisation */
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    ((Instance *)instance)->mode = TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    Instance *inst = (Instance *)instance;
    lti_reset(&inst->sys);
    inst->time = 0.0;
    inst->mode = INSTANTIATED;
    return fmi3OK;
}

/* ------------------------------------------------------------ get and set */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    size_t i;
    if (nValues < nValueReferences) return fmi3Error;
    for (i = 0; i < nValueReferences; i++) {
        if (valueReferences[i] == time_reference(inst)) values[i] = inst->time;
        else if (lti_get_real(&inst->sys, valueReferences[i], &values[i]) != 0) {
            log_message(inst, fmi3Error, "logStatusError", "Get Float64 is not allowed for value reference %u",
                        valueReferences[i]);
            return fmi3Error;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    size_t i;
    if (nValues < nValueReferences) return fmi3Error;
    for (i = 0; i < nValueReferences; i++)
        if (valueReferences[i] >= (unsigned)inst->sys.model.m) {
            log_message(inst, fmi3Error, "logStatusError",
                        "Set Float64 is not allowed for value reference %u: only the inputs (0 .. %d) can be set; "
                        "parameters are frozen at export (gustfmu export-native --set NAME=VALUE)",
                        valueReferences[i], inst->sys.model.m - 1);
            return fmi3Error;
        }
    for (i = 0; i < nValueReferences; i++) lti_set_input(&inst->sys, valueReferences[i], values[i]);
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Boolean values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    size_t i;
    if (nValues < nValueReferences) return fmi3Error;
    for (i = 0; i < nValueReferences; i++) {
        int b;
        if (lti_get_boolean(&inst->sys, valueReferences[i], &b) != 0) {
            log_message(inst, fmi3Error, "logStatusError", "Get Boolean is not allowed for value reference %u",
                        valueReferences[i]);
            return fmi3Error;
        }
        values[i] = b ? fmi3True : fmi3False;
    }
    return fmi3OK;
}

static fmi3Status refuse(fmi3Instance instance, const char *what)
{
    log_message((Instance *)instance, fmi3Error, "logStatusError", "%s is not supported by this FMU", what);
    return fmi3Error;
}

/* The FMU has Float64 and Boolean variables only: every other type's accessors refuse. */
#define REFUSE_ACCESS(name, type)                                                                            \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                    type values[], size_t nValues)                                                          \
    {                                                                                                        \
        (void)valueReferences; (void)values; (void)nValues;                                                  \
        return nValueReferences == 0 ? fmi3OK : refuse(instance, #name);                                     \
    }
REFUSE_ACCESS(fmi3GetFloat32, fmi3Float32)
REFUSE_ACCESS(fmi3GetInt8, fmi3Int8)
REFUSE_ACCESS(fmi3GetUInt8, fmi3UInt8)
REFUSE_ACCESS(fmi3GetInt16, fmi3Int16)
REFUSE_ACCESS(fmi3GetUInt16, fmi3UInt16)
REFUSE_ACCESS(fmi3GetInt32, fmi3Int32)
REFUSE_ACCESS(fmi3GetUInt32, fmi3UInt32)
REFUSE_ACCESS(fmi3GetInt64, fmi3Int64)
REFUSE_ACCESS(fmi3GetUInt64, fmi3UInt64)
REFUSE_ACCESS(fmi3GetString, fmi3String)
REFUSE_ACCESS(fmi3SetFloat32, const fmi3Float32)
REFUSE_ACCESS(fmi3SetInt8, const fmi3Int8)
REFUSE_ACCESS(fmi3SetUInt8, const fmi3UInt8)
REFUSE_ACCESS(fmi3SetInt16, const fmi3Int16)
REFUSE_ACCESS(fmi3SetUInt16, const fmi3UInt16)
REFUSE_ACCESS(fmi3SetInt32, const fmi3Int32)
REFUSE_ACCESS(fmi3SetUInt32, const fmi3UInt32)
REFUSE_ACCESS(fmi3SetInt64, const fmi3Int64)
REFUSE_ACCESS(fmi3SetUInt64, const fmi3UInt64)
REFUSE_ACCESS(fmi3SetString, const fmi3String)
REFUSE_ACCESS(fmi3SetBoolean, const fmi3Boolean)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    (void)valueReferences; (void)valueSizes; (void)values; (void)nValues;
    return nValueReferences == 0 ? fmi3OK : refuse(instance, "fmi3GetBinary");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)valueReferences; (void)valueSizes; (void)values; (void)nValues;
    return nValueReferences == 0 ? fmi3OK : refuse(instance, "fmi3SetBinary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Clock values[])
{
    (void)valueReferences; (void)values;
    return nValueReferences == 0 ? fmi3OK : refuse(instance, "fmi3GetClock");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[])
{
    (void)valueReferences; (void)values;
    return nValueReferences == 0 ? fmi3OK : refuse(instance, "fmi3SetClock");
}

/* -------------------------------------------------------------- dependencies */
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference, size_t *nDependencies)
{
    (void)valueReference; (void)nDependencies;
    return refuse(instance, "fmi3GetNumberOfVariableDependencies (see ModelStructure)");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent, size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[], size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies)
{
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies;
    return refuse(instance, "fmi3GetVariableDependencies (see ModelStructure)");
}

/* --------------------------------------------------------------------- state */
/* an FMU state is a snapshot of the core's (lti_save) */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    Instance *inst = (Instance *)instance;
    double *s = (*FMUState != NULL) ? (double *)*FMUState : calloc(lti_snapshot_size(&inst->sys), sizeof(double));
    if (s == NULL) return fmi3Error;
    lti_save(&inst->sys, inst->time, (int)inst->mode, s);
    *FMUState = s;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    Instance *inst = (Instance *)instance;
    int mode;
    if (FMUState == NULL) return fmi3Error;
    lti_restore(&inst->sys, (const double *)FMUState, &inst->time, &mode);
    inst->mode = (Mode)mode;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    (void)instance;
    if (FMUState != NULL && *FMUState != NULL) {
        free(*FMUState);
        *FMUState = NULL;
    }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    (void)FMUState;
    *size = lti_serialized_size(&((Instance *)instance)->sys);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size)
{
    Instance *inst = (Instance *)instance;
    if (FMUState == NULL || size < lti_serialized_size(&inst->sys)) {
        log_message(inst, fmi3Error, "logStatusError", "serialisation buffer of %lu bytes is too small", (unsigned long)size);
        return fmi3Error;
    }
    lti_serialize(&inst->sys, (const double *)FMUState, (unsigned char *)serializedState);
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size, fmi3FMUState *FMUState)
{
    Instance *inst = (Instance *)instance;
    double *s = (*FMUState != NULL) ? (double *)*FMUState : calloc(lti_snapshot_size(&inst->sys), sizeof(double));
    int problem;
    if (s == NULL) return fmi3Error;
    problem = lti_deserialize(&inst->sys, (const unsigned char *)serializedState, size, s);
    if (problem != 0) {
        if (*FMUState == NULL) free(s);
        log_message(inst, fmi3Error, "logStatusError", problem == -1 ? "serialised state has %lu bytes, expected %lu"
                    : "serialised state of %lu bytes belongs to another model (expected %lu bytes of this one)",
                    (unsigned long)size, (unsigned long)lti_serialized_size(&inst->sys));
        return fmi3Error;
    }
    *FMUState = s;
    return fmi3OK;
}

/* ---------------------------------------------- what a linear CS FMU lacks */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity; (void)nSensitivity;
    return refuse(instance, "fmi3GetDirectionalDerivative");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity; (void)nSensitivity;
    return refuse(instance, "fmi3GetAdjointDerivative");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { return refuse(instance, "fmi3EnterConfigurationMode"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { return refuse(instance, "fmi3ExitConfigurationMode"); }
fmi3Status fmi3EnterEventMode(fmi3Instance instance) { return refuse(instance, "fmi3EnterEventMode"); }
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { return refuse(instance, "fmi3EvaluateDiscreteStates"); }

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate, fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged, fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged; (void)nextEventTimeDefined; (void)nextEventTime;
    return refuse(instance, "fmi3UpdateDiscreteStates");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences; (void)nValueReferences; (void)intervals; (void)qualifiers;
    return refuse(instance, "fmi3GetIntervalDecimal");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions; (void)qualifiers;
    return refuse(instance, "fmi3GetIntervalFraction");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                               fmi3Float64 shifts[])
{
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    return refuse(instance, "fmi3GetShiftDecimal");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return refuse(instance, "fmi3GetShiftFraction");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                                  const fmi3Float64 intervals[])
{
    (void)valueReferences; (void)nValueReferences; (void)intervals;
    return refuse(instance, "fmi3SetIntervalDecimal");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return refuse(instance, "fmi3SetIntervalFraction");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                               const fmi3Float64 shifts[])
{
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    return refuse(instance, "fmi3SetShiftDecimal");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    return refuse(instance, "fmi3SetShiftFraction");
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { return refuse(instance, "fmi3EnterContinuousTimeMode"); }

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return refuse(instance, "fmi3CompletedIntegratorStep");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    return refuse(instance, "fmi3SetTime");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    (void)continuousStates; (void)nContinuousStates;
    return refuse(instance, "fmi3SetContinuousStates");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t nContinuousStates)
{
    (void)derivatives; (void)nContinuousStates;
    return refuse(instance, "fmi3GetContinuousStateDerivatives");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators)
{
    (void)eventIndicators; (void)nEventIndicators;
    return refuse(instance, "fmi3GetEventIndicators");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    (void)continuousStates; (void)nContinuousStates;
    return refuse(instance, "fmi3GetContinuousStates");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates)
{
    (void)nominals; (void)nContinuousStates;
    return refuse(instance, "fmi3GetNominalsOfContinuousStates");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    (void)instance;
    *nEventIndicators = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    (void)instance;
    *nContinuousStates = 0;
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    (void)valueReferences; (void)nValueReferences; (void)orders; (void)values; (void)nValues;
    return refuse(instance, "fmi3GetOutputDerivatives");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference, fmi3Float64 activationTime)
{
    (void)clockReference; (void)activationTime;
    return refuse(instance, "fmi3ActivateModelPartition");
}

/* ------------------------------------------------------------- co-simulation */
fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    Instance *inst = (Instance *)instance;
    double h = communicationStepSize;
    int bad;
    (void)noSetFMUStatePriorToCurrentPoint;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = currentCommunicationPoint;
    if (inst->mode != STEPPING) {
        log_message(inst, fmi3Error, "logStatusError", "fmi3DoStep is allowed only after fmi3ExitInitializationMode");
        return fmi3Error;
    }
    bad = lti_bad_input(&inst->sys);
    if (bad >= 0) {
        log_message(inst, fmi3Discard, "logStatusDiscard",
                    "input %s = %g at t = %.17g s is not finite: step discarded, state kept",
                    inst->sys.model.input_names[bad], inst->sys.u[bad], currentCommunicationPoint);
        return fmi3Discard;
    }
    if (!(h > 0.0 && h <= LTI_MAX_STEP)) { /* NaN too */
        log_message(inst, fmi3Discard, "logStatusDiscard", "communication step size %g at t = %g s must be > 0 and "
                    "at most %g s", h, currentCommunicationPoint, LTI_MAX_STEP);
        return fmi3Discard;
    }
    if (lti_step(&inst->sys, h) != 0) {
        log_message(inst, fmi3Discard, "logStatusDiscard", "communication step size %g at t = %g s is too long: its "
                    "state transition is not finite; step discarded, state kept", h, currentCommunicationPoint);
        return fmi3Discard;
    }
    inst->time = currentCommunicationPoint + h;
    *lastSuccessfulTime = inst->time;
    return fmi3OK;
}
