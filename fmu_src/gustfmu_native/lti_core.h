/*
 * A generic linear time-invariant system with held inputs, advanced exactly:
 *
 *     dx/dt = A x + B u,   y = C x + D u,   q_i = k_i (Cq_i x + Dq_i u)^2 / 2
 *
 * with m inputs held constant over each step: x+ = Phi x + Gamma u, Phi = expm(A h),
 * Gamma = int_0^h expm(A s) ds B. The outputs y (linear) and q (quadratic) are those
 * of the current state and the inputs in force, so an output with direct feedthrough
 * follows a new input at once. The same system also answers a host that integrates it
 * itself: the state derivative A x + B u of the inputs as they are (not held), and the
 * exact partial derivatives of every output and state derivative (A, B, C, D, and the
 * quadratic outputs' gradients at the current point). There is no physics and no FMI
 * here: the matrices come from a model file (format in lti_core.c) and the FMI glue
 * (fmi_instance.c, fmi2_glue.c, fmi3_glue.c) maps value references onto this core.
 *
 * The stored realisation may be balanced: x = S x' with S = diag(scale), powers of two;
 * the core steps x' and shows x (the scaling is exact, so every value is the unbalanced
 * system's to the last bit).
 */
#ifndef LTI_CORE_H
#define LTI_CORE_H

#include <stddef.h>

#define LTI_CACHE_SIZE 4
#define LTI_NAME_SIZE 64

typedef void *(*lti_allocate)(size_t count, size_t size);
typedef void (*lti_release)(void *memory);

typedef struct {
    int n;              /* states */
    int m;              /* inputs */
    int p;              /* linear outputs */
    int nq;             /* quadratic outputs */
    int nr;             /* real constants */
    int nb;             /* boolean constants */
    int ns;             /* state variables with value references: 0, or n (states, then their derivatives) */
    double *A, *B, *C, *D;      /* row major: n x n, n x m, p x n, p x m */
    double *Cq, *Dq, *kq;       /* nq x n, nq x m, nq */
    double *scale;              /* n: x = scale * x' (powers of two) */
    double *u_start;            /* m */
    double *real_constants;     /* nr */
    int *bool_constants;        /* nb */
    char (*input_names)[LTI_NAME_SIZE];
    char token[128];            /* the GUID or instantiation token the model file belongs to */
    char warning[1024];         /* to log at initialisation when not empty */
} LtiModel;

typedef struct {
    double h;           /* step size; 0: unused */
    double *M;          /* n x (n + m): [Phi, Gamma] */
} LtiStepMatrix;

typedef struct {
    lti_allocate allocate;
    lti_release release;
    LtiModel model;
    double *x;          /* n: the state at the current point */
    double *u;          /* m: the inputs in force */
    double *operand;    /* n + m: [x; u] of a step */
    double *work;       /* scratch for expm */
    LtiStepMatrix cache[LTI_CACHE_SIZE];
    int cache_next;
} LtiSystem;

/* Read the model file at path into sys (allocates); NULL on success, else what went wrong. */
const char *lti_load(LtiSystem *sys, const char *path, lti_allocate allocate, lti_release release);
void lti_free(LtiSystem *sys);
/* Back to rest: x = 0, u = the inputs' start values. */
void lti_reset(LtiSystem *sys);
/* The longest step the FMI glue lets the core take [s]: gustfmu_contract.interface.MAX_STEP_SIZE. */
#define LTI_MAX_STEP 1e6
/* Advance the state over a step h with the inputs held; 0 on success, -1 (state kept) if the
   step's transition is not finite: a step so long that the exponential overflows. */
int lti_step(LtiSystem *sys, double h);
/* Linear output i and quadratic output i of the current state and inputs. */
double lti_output(const LtiSystem *sys, int i);
double lti_quadratic(const LtiSystem *sys, int i);
/* The first input that is not finite, or -1. */
int lti_bad_input(const LtiSystem *sys);

/* The states x (unbalanced), read and written as a whole; and dx/dt = A x + B u of the
 * inputs in force (an input an equation does not depend on takes no part). */
void lti_get_states(const LtiSystem *sys, double *x);
void lti_set_states(LtiSystem *sys, const double *x);
void lti_derivatives(const LtiSystem *sys, double *dx);
/* The partial derivative of the variable `unknown` (an output, quadratic output or state
 * derivative) with respect to `known` (an input or a state) at the current point:
 * 0 on success, -1 if unknown is not such a variable, -2 if known is not. */
int lti_partial(const LtiSystem *sys, unsigned unknown, unsigned known, double *value);

/* Value references: one counter for all types, in the model file's layout:
 *     inputs 0 .. m-1, linear outputs m .. m+p-1, quadratic outputs .. m+p+nq-1,
 *     Real constants .. m+p+nq+nr-1, Boolean constants .. m+p+nq+nr+nb-1,
 *     then, if ns = n: the states (ns of them) and their derivatives (ns).
 * 0 on success, -1 if vr is not a variable of that kind. */
int lti_get_real(const LtiSystem *sys, unsigned vr, double *value);
int lti_set_input(LtiSystem *sys, unsigned vr, double value);
int lti_set_state(LtiSystem *sys, unsigned vr, double value);
/* 1 if vr is an input, 2 if it is a state variable, 0 otherwise. */
int lti_settable(const LtiSystem *sys, unsigned vr);
int lti_get_boolean(const LtiSystem *sys, unsigned vr, int *value);
/* The number of value references (the first one past the layout). */
unsigned lti_variable_count(const LtiSystem *sys);

/* Snapshots of the state for FMU state get/set: the glue's time and mode, then x and u. */
size_t lti_snapshot_size(const LtiSystem *sys);  /* in doubles */
void lti_save(const LtiSystem *sys, double time, int mode, double *snapshot);
void lti_restore(LtiSystem *sys, const double *snapshot, double *time, int *mode);
/* Serialised snapshots: a header (magic, n, m) that a restore checks, then the doubles. */
size_t lti_serialized_size(const LtiSystem *sys);
void lti_serialize(const LtiSystem *sys, const double *snapshot, unsigned char *bytes);
/* 0 on success, -1 for a wrong size, -2 for another model's state. */
int lti_deserialize(const LtiSystem *sys, const unsigned char *bytes, size_t size, double *snapshot);

#endif
