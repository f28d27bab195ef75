/*
 * FMI 3.0 glue over the shared instance lifecycle (fmi_instance.h) and the generic
 * linear-system core (lti_core.h), beside the FMI 2.0 glue: model exchange and
 * co-simulation in one binary. This file only translates FMI 3.0's types into the shared
 * calls; which call is allowed when is the table in fmi_instance.c. The model description
 * (written from the gustfmu contract) lists Float64 and Boolean variables with the
 * value-reference layout of lti_core.h, and the independent variable `time` at the first
 * value reference past it.
 *
 * Outputs are live: after fmi3SetFloat64 of an input, an output with direct feedthrough
 * returns the new value without a step. A non-finite input or a bad step size makes
 * fmi3DoStep return fmi3Discard with lastSuccessfulTime at the current point, and keeps
 * the state. Scheduled execution, event mode in co-simulation, clocks and the types the
 * FMU does not have are not supported: their entry points exist (the standard requires
 * them) and refuse.
 */

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmi_instance.h"

#define INSTANCE(c) Instance *inst = (Instance *)(c); if (inst == NULL) return fmi3Error

static void emit(const Instance *inst, Status status, const char *category, const char *message)
{
    ((fmi3LogMessageCallback)inst->host.logger)(inst->host.environment, (fmi3Status)status, category, message);
}

static Instance *instantiate(Interface interface, fmi3String instanceName, fmi3String instantiationToken,
                             fmi3String resourcePath, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                             fmi3LogMessageCallback logMessage)
{
    Host host;
    char path[4096];
    size_t len;
    host.version = 3;
    host.environment = instanceEnvironment;
    host.logger = (AnyFunction)logMessage;
    host.emit = emit;
    host.allocate = calloc;
    host.release = free;
    /* the resource path is a native path with a trailing separator (FMI 3.0, 2.3.1) */
    snprintf(path, sizeof path, "%s", resourcePath ? resourcePath : "");
    len = strlen(path);
    if (len > 0 && path[len - 1] != '/' && path[len - 1] != '\\') strncat(path, "/", sizeof path - len - 1);
    strncat(path, "lti_model.txt", sizeof path - strlen(path) - 1);
    return instance_new(&host, interface, instanceName, instantiationToken, path, loggingOn);
}

/* ------------------------------------------------------- instance lifecycle */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories, const fmi3String categories[])
{
    INSTANCE(instance);
    (void)nCategories; (void)categories;
    return (fmi3Status)instance_set_debug_logging(inst, loggingOn);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (eventModeUsed) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                                   "event mode is not supported in co-simulation (the FMU has no events)");
        return NULL;
    }
    return instantiate(CO_SIMULATION, instanceName, instantiationToken, resourcePath, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                          fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)visible;
    return instantiate(MODEL_EXCHANGE, instanceName, instantiationToken, resourcePath, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                               fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "scheduled execution is not supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { instance_free((Instance *)instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    INSTANCE(instance);
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    return (fmi3Status)instance_enter_initialization(inst, startTime);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    INSTANCE(instance);
    return (fmi3Status)instance_exit_initialization(inst);
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    INSTANCE(instance);
    return (fmi3Status)instance_change_mode(inst, F_ENTER_STEP_MODE);
}

fmi3Status fmi3Terminate(fmi3Instance instance) { INSTANCE(instance); return (fmi3Status)instance_terminate(inst); }
fmi3Status fmi3Reset(fmi3Instance instance) { INSTANCE(instance); return (fmi3Status)instance_reset(inst); }

/* ------------------------------------------------------------ get and set */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues)
{
    INSTANCE(instance);
    if (nValues < nValueReferences) return fmi3Error;
    return (fmi3Status)instance_get_real(inst, valueReferences, nValueReferences, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues)
{
    INSTANCE(instance);
    if (nValues < nValueReferences) return fmi3Error;
    return (fmi3Status)instance_set_real(inst, valueReferences, nValueReferences, values);
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Boolean values[], size_t nValues)
{
    size_t i;
    INSTANCE(instance);
    if (nValues < nValueReferences) return fmi3Error;
    for (i = 0; i < nValueReferences; i++) { /* fmi3Boolean is a bool: one at a time */
        int b;
        Status status = instance_get_boolean(inst, &valueReferences[i], 1, &b);
        if (status != STATUS_OK) return (fmi3Status)status;
        values[i] = b ? fmi3True : fmi3False;
    }
    return fmi3OK;
}

static fmi3Status refuse(fmi3Instance instance, const char *what)
{
    INSTANCE(instance);
    return (fmi3Status)instance_refuse(inst, what);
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
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    INSTANCE(instance);
    return (fmi3Status)instance_get_state(inst, FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    INSTANCE(instance);
    return (fmi3Status)instance_set_state(inst, FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    INSTANCE(instance);
    return (fmi3Status)instance_free_state(inst, FMUState);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    INSTANCE(instance);
    (void)FMUState;
    return (fmi3Status)instance_serialized_size(inst, size);
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size)
{
    INSTANCE(instance);
    return (fmi3Status)instance_serialize(inst, FMUState, (unsigned char *)serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size, fmi3FMUState *FMUState)
{
    INSTANCE(instance);
    return (fmi3Status)instance_deserialize(inst, (const unsigned char *)serializedState, size, FMUState);
}

/* --------------------------------------------------------------- derivatives */
static fmi3Status derivative(fmi3Instance instance, Function f, const fmi3ValueReference unknowns[], size_t nUnknowns,
                             const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                             fmi3Float64 sensitivity[], size_t nSensitivity)
{   /* scalar variables only: a directional derivative seeds the knowns, an adjoint one the unknowns */
    const int adjoint = f == F_ADJOINT_DERIVATIVE;
    INSTANCE(instance);
    if (nSeed != (adjoint ? nUnknowns : nKnowns) || nSensitivity != (adjoint ? nKnowns : nUnknowns)) {
        instance_log(inst, STATUS_ERROR, "%s: %lu seeds and %lu sensitivities for %lu unknowns and %lu knowns",
                     instance_function_name(inst, f), (unsigned long)nSeed, (unsigned long)nSensitivity,
                     (unsigned long)nUnknowns, (unsigned long)nKnowns);
        return fmi3Error;
    }
    return (fmi3Status)instance_derivative(inst, f, unknowns, nUnknowns, knowns, nKnowns, seed, sensitivity);
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    return derivative(instance, F_DIRECTIONAL_DERIVATIVE, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity,
                      nSensitivity);
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    return derivative(instance, F_ADJOINT_DERIVATIVE, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity,
                      nSensitivity);
}

/* ------------------------------------------------------------ model exchange */
fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    INSTANCE(instance);
    return (fmi3Status)instance_change_mode(inst, F_ENTER_EVENT_MODE);
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate, fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged, fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
{
    Status status;
    INSTANCE(instance);
    status = instance_change_mode(inst, F_UPDATE_DISCRETE_STATES);
    if (status == STATUS_OK) { /* no events: nothing changes, no more iterations, no time event */
        *discreteStatesNeedUpdate = fmi3False;
        *terminateSimulation = fmi3False;
        *nominalsOfContinuousStatesChanged = fmi3False;
        *valuesOfContinuousStatesChanged = fmi3False;
        *nextEventTimeDefined = fmi3False;
        *nextEventTime = 0.0;
    }
    return (fmi3Status)status;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    INSTANCE(instance);
    return (fmi3Status)instance_change_mode(inst, F_ENTER_CONTINUOUS_TIME_MODE);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    Status status;
    INSTANCE(instance);
    (void)noSetFMUStatePriorToCurrentPoint;
    status = instance_change_mode(inst, F_COMPLETED_INTEGRATOR_STEP);
    if (status == STATUS_OK) {
        *enterEventMode = fmi3False;
        *terminateSimulation = fmi3False;
    }
    return (fmi3Status)status;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) { INSTANCE(instance); return (fmi3Status)instance_set_time(inst, time); }

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    INSTANCE(instance);
    return (fmi3Status)instance_set_continuous_states(inst, continuousStates, nContinuousStates);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t nContinuousStates)
{
    INSTANCE(instance);
    return (fmi3Status)instance_get_derivatives(inst, derivatives, nContinuousStates);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators)
{
    INSTANCE(instance);
    (void)eventIndicators;
    return (fmi3Status)instance_get_event_indicators(inst, nEventIndicators);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    INSTANCE(instance);
    return (fmi3Status)instance_get_continuous_states(inst, continuousStates, nContinuousStates);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates)
{
    INSTANCE(instance);
    return (fmi3Status)instance_get_nominals(inst, nominals, nContinuousStates);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    INSTANCE(instance);
    *nEventIndicators = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    INSTANCE(instance);
    *nContinuousStates = instance_continuous_state_count(inst);
    return fmi3OK;
}

/* ------------------------------------------------------ what the FMU lacks */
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
    Status status;
    INSTANCE(instance);
    (void)noSetFMUStatePriorToCurrentPoint;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    status = instance_do_step(inst, currentCommunicationPoint, communicationStepSize);
    *lastSuccessfulTime = status == STATUS_OK ? inst->time : currentCommunicationPoint;
    return (fmi3Status)status;
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { return refuse(instance, "fmi3EnterConfigurationMode"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { return refuse(instance, "fmi3ExitConfigurationMode"); }
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { return refuse(instance, "fmi3EvaluateDiscreteStates"); }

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
