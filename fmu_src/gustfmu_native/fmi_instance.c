/*
 * The shared instance lifecycle of the FMI 2.0 and 3.0 glue (see fmi_instance.h).
 *
 * Model exchange: after initialisation the instance is in event mode; the FMU has no events,
 * so an update of the discrete states asks for no more, and the host enters continuous-time
 * mode, where it sets the time, the states and the inputs (continuous: used as they are, not
 * held) and reads the derivatives dx/dt = A x + B u and the outputs. Co-simulation: after
 * initialisation the instance is in step mode; each step advances the state exactly for the
 * inputs held over it. A call outside its modes is an error the instance survives (its mode
 * is kept).
 */

#include "fmi_instance.h"
#include "live_instances.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define MESSAGE_SIZE 2048

#define ANY (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS_TIME | MODE_STEP | MODE_TERMINATED)
#define RUNNING (MODE_EVENT | MODE_CONTINUOUS_TIME | MODE_STEP)
#define INITIALIZED (MODE_INITIALIZATION | RUNNING | MODE_TERMINATED)
#define MODEL_EXCHANGE_RUNNING (MODE_EVENT | MODE_CONTINUOUS_TIME)

typedef struct {
    const char *name[2]; /* FMI 2.0, FMI 3.0; NULL: no such function in that version */
    int allowed[2];      /* the modes it may be called in */
} Rule;

/* Every mode-dependent FMI function: where the standards (FMI 2.0.4 section 3.2.3 and 4.2.4,
 * FMI 3.0 section 3.2 and 4.2) allow it. Model exchange reaches only event and continuous-time
 * mode, co-simulation only step mode, so a function of the other interface is refused by its
 * modes alone. */
static const Rule RULES[F_COUNT] = {
    [F_SET_DEBUG_LOGGING] = {{"fmi2SetDebugLogging", "fmi3SetDebugLogging"}, {ANY, ANY}},
    [F_SETUP_EXPERIMENT] = {{"fmi2SetupExperiment", NULL}, {MODE_INSTANTIATED, 0}},
    [F_ENTER_INITIALIZATION_MODE] = {{"fmi2EnterInitializationMode", "fmi3EnterInitializationMode"},
                                     {MODE_INSTANTIATED, MODE_INSTANTIATED}},
    [F_EXIT_INITIALIZATION_MODE] = {{"fmi2ExitInitializationMode", "fmi3ExitInitializationMode"},
                                    {MODE_INITIALIZATION, MODE_INITIALIZATION}},
    [F_TERMINATE] = {{"fmi2Terminate", "fmi3Terminate"}, {RUNNING, RUNNING}},
    [F_RESET] = {{"fmi2Reset", "fmi3Reset"}, {ANY, ANY}},
    [F_GET_REAL] = {{"fmi2GetReal", "fmi3GetFloat64"}, {INITIALIZED, MODE_INSTANTIATED | INITIALIZED}},
    [F_SET_REAL] = {{"fmi2SetReal", "fmi3SetFloat64"}, {MODE_INSTANTIATED | MODE_INITIALIZATION | RUNNING,
                                                          MODE_INSTANTIATED | MODE_INITIALIZATION | RUNNING}},
    [F_GET_BOOLEAN] = {{"fmi2GetBoolean", "fmi3GetBoolean"}, {INITIALIZED, MODE_INSTANTIATED | INITIALIZED}},
    [F_GET_FMU_STATE] = {{"fmi2GetFMUstate", "fmi3GetFMUState"}, {ANY, ANY}},
    [F_SET_FMU_STATE] = {{"fmi2SetFMUstate", "fmi3SetFMUState"}, {ANY, ANY}},
    [F_FREE_FMU_STATE] = {{"fmi2FreeFMUstate", "fmi3FreeFMUState"}, {ANY, ANY}},
    [F_SERIALIZED_FMU_STATE_SIZE] = {{"fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"}, {ANY, ANY}},
    [F_SERIALIZE_FMU_STATE] = {{"fmi2SerializeFMUstate", "fmi3SerializeFMUState"}, {ANY, ANY}},
    [F_DESERIALIZE_FMU_STATE] = {{"fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"}, {ANY, ANY}},
    [F_DIRECTIONAL_DERIVATIVE] = {{"fmi2GetDirectionalDerivative", "fmi3GetDirectionalDerivative"},
                                  {INITIALIZED, INITIALIZED}},
    [F_ADJOINT_DERIVATIVE] = {{NULL, "fmi3GetAdjointDerivative"}, {0, INITIALIZED}},
    [F_ENTER_EVENT_MODE] = {{"fmi2EnterEventMode", "fmi3EnterEventMode"},
                            {MODEL_EXCHANGE_RUNNING, MODE_CONTINUOUS_TIME}},
    [F_UPDATE_DISCRETE_STATES] = {{"fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates"}, {MODE_EVENT, MODE_EVENT}},
    [F_ENTER_CONTINUOUS_TIME_MODE] = {{"fmi2EnterContinuousTimeMode", "fmi3EnterContinuousTimeMode"},
                                      {MODE_EVENT, MODE_EVENT}},
    [F_COMPLETED_INTEGRATOR_STEP] = {{"fmi2CompletedIntegratorStep", "fmi3CompletedIntegratorStep"},
                                     {MODE_CONTINUOUS_TIME, MODE_CONTINUOUS_TIME}},
    [F_SET_TIME] = {{"fmi2SetTime", "fmi3SetTime"}, {MODEL_EXCHANGE_RUNNING, MODEL_EXCHANGE_RUNNING}},
    [F_SET_CONTINUOUS_STATES] = {{"fmi2SetContinuousStates", "fmi3SetContinuousStates"},
                                 {MODE_CONTINUOUS_TIME, MODE_CONTINUOUS_TIME}},
    [F_GET_DERIVATIVES] = {{"fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives"},
                           {MODEL_EXCHANGE_RUNNING | MODE_TERMINATED,
                            MODE_INITIALIZATION | MODEL_EXCHANGE_RUNNING | MODE_TERMINATED}},
    [F_GET_EVENT_INDICATORS] = {{"fmi2GetEventIndicators", "fmi3GetEventIndicators"},
                                {MODE_INITIALIZATION | MODEL_EXCHANGE_RUNNING | MODE_TERMINATED,
                                 MODE_INITIALIZATION | MODEL_EXCHANGE_RUNNING | MODE_TERMINATED}},
    [F_GET_CONTINUOUS_STATES] = {{"fmi2GetContinuousStates", "fmi3GetContinuousStates"},
                                 {MODE_INITIALIZATION | MODEL_EXCHANGE_RUNNING | MODE_TERMINATED,
                                  MODE_INITIALIZATION | MODEL_EXCHANGE_RUNNING | MODE_TERMINATED}},
    [F_GET_NOMINALS_OF_CONTINUOUS_STATES] = {{"fmi2GetNominalsOfContinuousStates", "fmi3GetNominalsOfContinuousStates"},
                                             {MODE_INSTANTIATED | MODEL_EXCHANGE_RUNNING | MODE_TERMINATED,
                                              MODE_INITIALIZATION | MODEL_EXCHANGE_RUNNING | MODE_TERMINATED}},
    [F_DO_STEP] = {{"fmi2DoStep", "fmi3DoStep"}, {MODE_STEP, MODE_STEP}},
    /* FMI 3.0 leaves a co-simulation's event mode by it; without event mode (hasEventMode =
       false) the instance is in step mode from initialisation on, where it changes nothing */
    [F_ENTER_STEP_MODE] = {{NULL, "fmi3EnterStepMode"}, {0, MODE_STEP}},
    [F_GET_STATUS] = {{"fmi2GetStatus", NULL}, {MODE_STEP | MODE_TERMINATED, 0}},
};

static const char *mode_name(int mode)
{
    switch (mode) {
    case MODE_INSTANTIATED: return "the instantiated mode";
    case MODE_INITIALIZATION: return "initialization mode";
    case MODE_EVENT: return "event mode";
    case MODE_CONTINUOUS_TIME: return "continuous-time mode";
    case MODE_STEP: return "step mode";
    default: return "the terminated state";
    }
}

static const char *category(Status status)
{
    static const char *names[] = {"logAll", "logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal"};
    return names[status];
}

void instance_log(const Instance *inst, Status status, const char *fmt, ...)
{
    char text[MESSAGE_SIZE];
    va_list args;
    if (inst == NULL || inst->host.logger == NULL) return;
    if (status == STATUS_OK && !inst->logging) return; /* errors and warnings always reach the host */
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    inst->host.emit(inst, status, category(status), text);
}

const char *instance_function_name(const Instance *inst, Function f)
{
    const char *name = RULES[f].name[inst->host.version == 3];
    return name ? name : "(a function of the other FMI version)";
}

int instance_allowed(const Instance *inst, Function f)
{
    if (RULES[f].allowed[inst->host.version == 3] & inst->mode) return 1;
    instance_log(inst, STATUS_ERROR, "%s is not allowed in %s of a %s instance", instance_function_name(inst, f),
                 mode_name(inst->mode), inst->interface == MODEL_EXCHANGE ? "model-exchange" : "co-simulation");
    return 0;
}

Status instance_refuse(const Instance *inst, const char *what)
{
    instance_log(inst, STATUS_ERROR, "%s is not supported by this FMU", what);
    return STATUS_ERROR;
}

#define REQUIRE(inst, f) do { if (!instance_allowed((inst), (f))) return STATUS_ERROR; } while (0)

/* ------------------------------------------------------------------ lifecycle */
/* The instance's memory back to the host (no longer live, or never). */
static void release_instance(Instance *inst)
{
    lti_release release = inst->host.release;
    lti_free(&inst->sys);
    release(inst->name);
    release(inst);
}

Instance *instance_new(const Host *host, Interface interface, const char *name, const char *token,
                       const char *model_path, int logging)
{
    Instance *inst;
    const char *problem;
    if (host->allocate == NULL || host->release == NULL) return NULL;
    inst = host->allocate(1, sizeof(Instance));
    if (inst == NULL) return NULL;
    inst->host = *host;
    inst->interface = interface;
    inst->logging = logging;
    inst->name = host->allocate(strlen(name ? name : "") + 1, 1);
    if (inst->name) strcpy(inst->name, name ? name : "");
    if (name == NULL) {
        instance_log(inst, STATUS_ERROR, "the instance name is NULL");
        release_instance(inst);
        return NULL;
    }
    problem = lti_load(&inst->sys, model_path, host->allocate, host->release);
    if (problem != NULL) {
        instance_log(inst, STATUS_ERROR, "%s: %s", model_path, problem);
    } else if (token == NULL || strcmp(token, inst->sys.model.token) != 0) {
        instance_log(inst, STATUS_ERROR, "%s %s does not match the model file's %s",
                     host->version == 2 ? "GUID" : "instantiation token", token ? token : "(null)", inst->sys.model.token);
        problem = "token";
    } else if (interface == MODEL_EXCHANGE && inst->sys.model.ns == 0) {
        instance_log(inst, STATUS_ERROR, "model exchange is not supported by this FMU: it was exported for "
                     "co-simulation only (gustfmu export-native --interface me or both)");
        problem = "interface";
    }
    if (problem == NULL && live_add(inst) != 0) {
        instance_log(inst, STATUS_ERROR, "out of memory");
        problem = "memory";
    }
    if (problem != NULL) {
        release_instance(inst);
        return NULL;
    }
    inst->mode = MODE_INSTANTIATED;
    instance_log(inst, STATUS_OK, "instantiated for %s: %d states, %d inputs, %d outputs",
                 interface == MODEL_EXCHANGE ? "model exchange" : "co-simulation", inst->sys.model.n,
                 inst->sys.model.m, inst->sys.model.p + inst->sys.model.nq);
    return inst;
}

void instance_free(Instance *inst)
{   /* a second free, or a pointer that is no live instance, is ignored (live_instances.h) */
    if (inst != NULL && live_remove(inst)) release_instance(inst);
}

Status instance_set_debug_logging(Instance *inst, int on)
{
    REQUIRE(inst, F_SET_DEBUG_LOGGING);
    inst->logging = on;
    return STATUS_OK;
}

Status instance_setup_experiment(Instance *inst, double start_time)
{
    REQUIRE(inst, F_SETUP_EXPERIMENT);
    inst->time = start_time;
    return STATUS_OK;
}

Status instance_enter_initialization(Instance *inst, double start_time)
{
    REQUIRE(inst, F_ENTER_INITIALIZATION_MODE);
    inst->time = start_time;
    inst->mode = MODE_INITIALIZATION;
    return STATUS_OK;
}

Status instance_exit_initialization(Instance *inst)
{
    REQUIRE(inst, F_EXIT_INITIALIZATION_MODE);
    inst->mode = inst->interface == MODEL_EXCHANGE ? MODE_EVENT : MODE_STEP;
    if (inst->sys.model.warning[0]) instance_log(inst, STATUS_WARNING, "%s", inst->sys.model.warning);
    return STATUS_OK;
}

Status instance_terminate(Instance *inst)
{
    REQUIRE(inst, F_TERMINATE);
    inst->mode = MODE_TERMINATED;
    return STATUS_OK;
}

Status instance_reset(Instance *inst)
{
    REQUIRE(inst, F_RESET);
    lti_reset(&inst->sys);
    inst->time = 0.0;
    inst->mode = MODE_INSTANTIATED;
    return STATUS_OK;
}

/* ------------------------------------------------------------------ variables */
unsigned instance_time_reference(const Instance *inst) { return lti_variable_count(&inst->sys); }

Status instance_get_real(const Instance *inst, const unsigned vr[], size_t n, double value[])
{
    size_t i;
    REQUIRE(inst, F_GET_REAL);
    for (i = 0; i < n; i++) {
        if (inst->host.version == 3 && vr[i] == instance_time_reference(inst)) value[i] = inst->time;
        else if (lti_get_real(&inst->sys, vr[i], &value[i]) != 0) {
            instance_log(inst, STATUS_ERROR, "%s is not allowed for value reference %u",
                         instance_function_name(inst, F_GET_REAL), vr[i]);
            return STATUS_ERROR;
        }
    }
    return STATUS_OK;
}

Status instance_set_real(Instance *inst, const unsigned vr[], size_t n, const double value[])
{
    size_t i;
    const int before_start = inst->mode & (MODE_INSTANTIATED | MODE_INITIALIZATION);
    REQUIRE(inst, F_SET_REAL);
    for (i = 0; i < n; i++) {
        int kind = lti_settable(&inst->sys, vr[i]);
        if (kind == 0) {
            instance_log(inst, STATUS_ERROR, "%s is not allowed for value reference %u: only the inputs (0 .. %d)%s can "
                         "be set; parameters are frozen at export (gustfmu export-native --set NAME=VALUE)",
                         instance_function_name(inst, F_SET_REAL), vr[i], inst->sys.model.m - 1,
                         inst->sys.model.ns ? " and, before initialisation ends, the states" : "");
            return STATUS_ERROR;
        }
        if (kind == 2 && !before_start) {
            instance_log(inst, STATUS_ERROR, "%s is not allowed for value reference %u in %s: a state is set by "
                         "%s there, or before initialisation ends", instance_function_name(inst, F_SET_REAL), vr[i],
                         mode_name(inst->mode), instance_function_name(inst, F_SET_CONTINUOUS_STATES));
            return STATUS_ERROR;
        }
    }
    for (i = 0; i < n; i++)
        if (lti_set_input(&inst->sys, vr[i], value[i]) != 0) lti_set_state(&inst->sys, vr[i], value[i]);
    return STATUS_OK;
}

Status instance_get_boolean(const Instance *inst, const unsigned vr[], size_t n, int value[])
{
    size_t i;
    REQUIRE(inst, F_GET_BOOLEAN);
    for (i = 0; i < n; i++)
        if (lti_get_boolean(&inst->sys, vr[i], &value[i]) != 0) {
            instance_log(inst, STATUS_ERROR, "%s is not allowed for value reference %u",
                         instance_function_name(inst, F_GET_BOOLEAN), vr[i]);
            return STATUS_ERROR;
        }
    return STATUS_OK;
}

/* ------------------------------------------------------------- model exchange */
Status instance_change_mode(Instance *inst, Function f)
{
    REQUIRE(inst, f);
    if (f == F_ENTER_EVENT_MODE) inst->mode = MODE_EVENT;
    else if (f == F_ENTER_CONTINUOUS_TIME_MODE) inst->mode = MODE_CONTINUOUS_TIME;
    return STATUS_OK; /* an update of the discrete states, or a completed integrator step: no events */
}

Status instance_set_time(Instance *inst, double time)
{
    REQUIRE(inst, F_SET_TIME);
    inst->time = time;
    return STATUS_OK;
}

size_t instance_continuous_state_count(const Instance *inst) { return (size_t)inst->sys.model.ns; }

static int state_count_is(const Instance *inst, Function f, size_t nx)
{
    if (nx == instance_continuous_state_count(inst)) return 1;
    instance_log(inst, STATUS_ERROR, "%s: %lu continuous states given, the FMU has %lu", instance_function_name(inst, f),
                 (unsigned long)nx, (unsigned long)instance_continuous_state_count(inst));
    return 0;
}

Status instance_set_continuous_states(Instance *inst, const double x[], size_t nx)
{
    REQUIRE(inst, F_SET_CONTINUOUS_STATES);
    if (!state_count_is(inst, F_SET_CONTINUOUS_STATES, nx)) return STATUS_ERROR;
    lti_set_states(&inst->sys, x);
    return STATUS_OK;
}

Status instance_get_continuous_states(const Instance *inst, double x[], size_t nx)
{
    REQUIRE(inst, F_GET_CONTINUOUS_STATES);
    if (!state_count_is(inst, F_GET_CONTINUOUS_STATES, nx)) return STATUS_ERROR;
    lti_get_states(&inst->sys, x);
    return STATUS_OK;
}

Status instance_get_derivatives(const Instance *inst, double dx[], size_t nx)
{
    int bad;
    REQUIRE(inst, F_GET_DERIVATIVES);
    if (!state_count_is(inst, F_GET_DERIVATIVES, nx)) return STATUS_ERROR;
    lti_derivatives(&inst->sys, dx);
    bad = lti_bad_input(&inst->sys);
    if (bad >= 0) { /* FMI: discard asks the integrator for a smaller step, or to stop */
        instance_log(inst, STATUS_DISCARD, "input %s = %g at t = %.17g s is not finite: no derivatives",
                     inst->sys.model.input_names[bad], inst->sys.u[bad], inst->time);
        return STATUS_DISCARD;
    }
    return STATUS_OK;
}

Status instance_get_nominals(const Instance *inst, double nominals[], size_t nx)
{
    size_t i;
    REQUIRE(inst, F_GET_NOMINALS_OF_CONTINUOUS_STATES);
    if (!state_count_is(inst, F_GET_NOMINALS_OF_CONTINUOUS_STATES, nx)) return STATUS_ERROR;
    for (i = 0; i < nx; i++) nominals[i] = 1.0;
    return STATUS_OK;
}

Status instance_get_event_indicators(const Instance *inst, size_t ni)
{
    REQUIRE(inst, F_GET_EVENT_INDICATORS);
    if (ni == 0) return STATUS_OK;
    instance_log(inst, STATUS_ERROR, "%s: %lu event indicators asked for, the FMU has none",
                 instance_function_name(inst, F_GET_EVENT_INDICATORS), (unsigned long)ni);
    return STATUS_ERROR;
}

/* ----------------------------------------------------------------- derivatives */
Status instance_derivative(const Instance *inst, Function f, const unsigned unknowns[], size_t n_unknowns,
                           const unsigned knowns[], size_t n_knowns, const double seed[], double sensitivity[])
{
    size_t i, j;
    REQUIRE(inst, f);
    for (i = 0; i < (f == F_ADJOINT_DERIVATIVE ? n_knowns : n_unknowns); i++) sensitivity[i] = 0.0;
    for (i = 0; i < n_unknowns; i++)
        for (j = 0; j < n_knowns; j++) {
            double partial;
            int problem = lti_partial(&inst->sys, unknowns[i], knowns[j], &partial);
            if (problem != 0) {
                instance_log(inst, STATUS_ERROR, problem == -1
                             ? "%s: value reference %u is not an output%s" : "%s: value reference %u is not an input%s",
                             instance_function_name(inst, f), problem == -1 ? unknowns[i] : knowns[j],
                             inst->sys.model.ns ? (problem == -1 ? " or a state derivative" : " or a state") : "");
                return STATUS_ERROR;
            }
            if (f == F_ADJOINT_DERIVATIVE) sensitivity[j] += partial * seed[i];
            else sensitivity[i] += partial * seed[j];
        }
    return STATUS_OK;
}

/* -------------------------------------------------------------- co-simulation */
Status instance_do_step(Instance *inst, double current, double h)
{
    int bad, problem;
    REQUIRE(inst, F_DO_STEP);
    bad = lti_bad_input(&inst->sys);
    if (bad >= 0) {
        instance_log(inst, STATUS_DISCARD, "input %s = %g at t = %.17g s is not finite: step discarded, state kept",
                     inst->sys.model.input_names[bad], inst->sys.u[bad], current);
        return STATUS_DISCARD;
    }
    if (!(h > 0.0 && h <= LTI_MAX_STEP)) { /* NaN too */
        instance_log(inst, STATUS_DISCARD, "communication step size %g at t = %g s must be > 0 and at most %g s", h,
                     current, LTI_MAX_STEP);
        return STATUS_DISCARD;
    }
    problem = lti_step(&inst->sys, h);
    if (problem == -2) {
        instance_log(inst, STATUS_DISCARD, "more than %d switches between regions in one step of %g s at t = %g s: "
                     "step discarded, state kept; reduce the step", LTI_MAX_SWITCHES, h, current);
        return STATUS_DISCARD;
    }
    if (problem != 0) {
        instance_log(inst, STATUS_DISCARD, "communication step size %g at t = %g s is too long: its state transition "
                     "is not finite; step discarded, state kept", h, current);
        return STATUS_DISCARD;
    }
    inst->time = current + h;
    return STATUS_OK;
}

/* ------------------------------------------------------------------ FMU states */
Status instance_get_state(Instance *inst, void **state)
{
    double *s;
    REQUIRE(inst, F_GET_FMU_STATE);
    s = (*state != NULL) ? (double *)*state : inst->host.allocate(lti_snapshot_size(&inst->sys), sizeof(double));
    if (s == NULL) return STATUS_ERROR;
    lti_save(&inst->sys, inst->time, inst->mode, s);
    *state = s;
    return STATUS_OK;
}

Status instance_set_state(Instance *inst, const void *state)
{
    REQUIRE(inst, F_SET_FMU_STATE);
    if (state == NULL) return STATUS_ERROR;
    lti_restore(&inst->sys, (const double *)state, &inst->time, &inst->mode);
    return STATUS_OK;
}

Status instance_free_state(Instance *inst, void **state)
{
    REQUIRE(inst, F_FREE_FMU_STATE);
    if (state != NULL && *state != NULL) {
        inst->host.release(*state);
        *state = NULL;
    }
    return STATUS_OK;
}

Status instance_serialized_size(Instance *inst, size_t *size)
{
    REQUIRE(inst, F_SERIALIZED_FMU_STATE_SIZE);
    *size = lti_serialized_size(&inst->sys);
    return STATUS_OK;
}

Status instance_serialize(Instance *inst, const void *state, unsigned char *bytes, size_t size)
{
    REQUIRE(inst, F_SERIALIZE_FMU_STATE);
    if (state == NULL || size < lti_serialized_size(&inst->sys)) {
        instance_log(inst, STATUS_ERROR, "serialisation buffer of %lu bytes is too small", (unsigned long)size);
        return STATUS_ERROR;
    }
    lti_serialize(&inst->sys, (const double *)state, bytes);
    return STATUS_OK;
}

Status instance_deserialize(Instance *inst, const unsigned char *bytes, size_t size, void **state)
{
    double *s;
    int problem;
    REQUIRE(inst, F_DESERIALIZE_FMU_STATE);
    s = (*state != NULL) ? (double *)*state : inst->host.allocate(lti_snapshot_size(&inst->sys), sizeof(double));
    if (s == NULL) return STATUS_ERROR;
    problem = lti_deserialize(&inst->sys, bytes, size, s);
    if (problem != 0) {
        if (*state == NULL) inst->host.release(s);
        instance_log(inst, STATUS_ERROR, problem == -1 ? "serialised state has %lu bytes, expected %lu"
                     : "serialised state of %lu bytes is of another layout version or another model's states, "
                       "inputs or regions (expected %lu bytes of this one, lti_core.h)",
                     (unsigned long)size, (unsigned long)lti_serialized_size(&inst->sys));
        return STATUS_ERROR;
    }
    *state = s;
    return STATUS_OK;
}
