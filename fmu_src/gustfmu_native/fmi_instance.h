/*
 * The instance lifecycle the FMI 2.0 and FMI 3.0 glue share (fmi2_glue.c, fmi3_glue.c), as the
 * Reference FMUs share theirs: one instance type over the linear-system core (lti_core.h), one
 * state machine for model exchange and co-simulation, and one table of the modes in which each
 * FMI function is allowed (fmi_instance.c). The glue only translates the FMI types of its
 * version into these calls; the status codes are FMI's (fmi2Status and fmi3Status agree on
 * OK, Warning, Discard, Error, Fatal).
 */
#ifndef FMI_INSTANCE_H
#define FMI_INSTANCE_H

#include <stddef.h>

#include "lti_core.h"

/* The modes of an instance, bit flags: FMI 2.0's and 3.0's state machines in one. */
enum {
    MODE_INSTANTIATED = 1 << 0,
    MODE_INITIALIZATION = 1 << 1,
    MODE_EVENT = 1 << 2,           /* model exchange */
    MODE_CONTINUOUS_TIME = 1 << 3, /* model exchange */
    MODE_STEP = 1 << 4,            /* co-simulation: step complete (2.0), step mode (3.0) */
    MODE_TERMINATED = 1 << 5
};

typedef enum { STATUS_OK, STATUS_WARNING, STATUS_DISCARD, STATUS_ERROR, STATUS_FATAL } Status;

typedef enum { MODEL_EXCHANGE, CO_SIMULATION } Interface;

/* The FMI functions whose calls depend on the mode: the rows of the table in fmi_instance.c.
 * The functions the FMU does not support at all refuse in every mode (instance_refuse). */
typedef enum {
    F_SET_DEBUG_LOGGING,
    F_SETUP_EXPERIMENT,
    F_ENTER_INITIALIZATION_MODE,
    F_EXIT_INITIALIZATION_MODE,
    F_TERMINATE,
    F_RESET,
    F_GET_REAL,
    F_SET_REAL,
    F_GET_BOOLEAN,
    F_GET_FMU_STATE,
    F_SET_FMU_STATE,
    F_FREE_FMU_STATE,
    F_SERIALIZED_FMU_STATE_SIZE,
    F_SERIALIZE_FMU_STATE,
    F_DESERIALIZE_FMU_STATE,
    F_DIRECTIONAL_DERIVATIVE,
    F_ADJOINT_DERIVATIVE,
    F_ENTER_EVENT_MODE,
    F_UPDATE_DISCRETE_STATES,
    F_ENTER_CONTINUOUS_TIME_MODE,
    F_COMPLETED_INTEGRATOR_STEP,
    F_SET_TIME,
    F_SET_CONTINUOUS_STATES,
    F_GET_DERIVATIVES,
    F_GET_EVENT_INDICATORS,
    F_GET_CONTINUOUS_STATES,
    F_GET_NOMINALS_OF_CONTINUOUS_STATES,
    F_DO_STEP,
    F_ENTER_STEP_MODE,
    F_GET_STATUS,
    F_COUNT
} Function;

typedef struct Instance Instance;
typedef void (*AnyFunction)(void);
/* The glue's call of the host's logger: inst->host.logger cast back to its FMI type. */
typedef void (*Emit)(const Instance *inst, Status status, const char *category, const char *message);

typedef struct {
    int version;            /* 2 or 3: the column of the table */
    void *environment;      /* the host's, handed back to its logger */
    AnyFunction logger;     /* the host's logger (may be NULL) */
    Emit emit;
    lti_allocate allocate;
    lti_release release;
} Host;

struct Instance {
    Host host;
    Interface interface;
    int mode;
    int logging;
    double time;
    char *name;
    LtiSystem sys;
};

/* A new instance of the model file at model_path, or NULL (the reason logged). */
Instance *instance_new(const Host *host, Interface interface, const char *name, const char *token,
                       const char *model_path, int logging);
void instance_free(Instance *inst);
void instance_log(const Instance *inst, Status status, const char *fmt, ...);
/* 1 if f may be called in the instance's mode; else 0, with the error logged. */
int instance_allowed(const Instance *inst, Function f);
/* The FMI name of f in the instance's FMI version. */
const char *instance_function_name(const Instance *inst, Function f);
/* Log "what is not supported by this FMU" and return STATUS_ERROR. */
Status instance_refuse(const Instance *inst, const char *what);

Status instance_set_debug_logging(Instance *inst, int on);
Status instance_setup_experiment(Instance *inst, double start_time);
Status instance_enter_initialization(Instance *inst, double start_time);
Status instance_exit_initialization(Instance *inst);
Status instance_terminate(Instance *inst);
Status instance_reset(Instance *inst);

/* Real (Float64) and Boolean variables; FMI 3.0's time has the first value reference past the core's. */
Status instance_get_real(const Instance *inst, const unsigned vr[], size_t n, double value[]);
Status instance_set_real(Instance *inst, const unsigned vr[], size_t n, const double value[]);
Status instance_get_boolean(const Instance *inst, const unsigned vr[], size_t n, int value[]);
unsigned instance_time_reference(const Instance *inst);

/* Model exchange. The FMU has no events: an event-mode iteration ends at once. */
Status instance_change_mode(Instance *inst, Function f); /* enter event / continuous-time mode, update, completed step */
Status instance_set_time(Instance *inst, double time);
Status instance_set_continuous_states(Instance *inst, const double x[], size_t nx);
Status instance_get_continuous_states(const Instance *inst, double x[], size_t nx);
Status instance_get_derivatives(const Instance *inst, double dx[], size_t nx);
Status instance_get_nominals(const Instance *inst, double nominals[], size_t nx);
Status instance_get_event_indicators(const Instance *inst, size_t ni);
size_t instance_continuous_state_count(const Instance *inst);

/* Exact directional (f = F_DIRECTIONAL_DERIVATIVE: sensitivity = J seed) and adjoint
 * (F_ADJOINT_DERIVATIVE: sensitivity = J^T seed) derivatives, J = d unknowns / d knowns. */
Status instance_derivative(const Instance *inst, Function f, const unsigned unknowns[], size_t n_unknowns,
                           const unsigned knowns[], size_t n_knowns, const double seed[], double sensitivity[]);

/* Co-simulation. */
Status instance_do_step(Instance *inst, double current, double h);

/* FMU states: snapshots of the core's, allocated with the host's functions. */
Status instance_get_state(Instance *inst, void **state);
Status instance_set_state(Instance *inst, const void *state);
Status instance_free_state(Instance *inst, void **state);
Status instance_serialized_size(Instance *inst, size_t *size);
Status instance_serialize(Instance *inst, const void *state, unsigned char *bytes, size_t size);
Status instance_deserialize(Instance *inst, const unsigned char *bytes, size_t size, void **state);

#endif
