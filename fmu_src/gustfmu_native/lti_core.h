/*
 * A generic piecewise-linear time-invariant system with held inputs, advanced exactly.
 *
 * One scalar switching function s = c x + d u splits the state space at R - 1 ascending edges
 * into R regions (R = 1: one linear system, no switching); in region r
 *
 *     dx/dt = A_r x + B_r u + e_r,   y = C_r x + D_r u + y0_r,
 *     q_i = kq_ri (Cq_ri x + Dq_ri u + q0_ri)^2 / 2
 *
 * with m inputs held constant over each step. Within a region the step is exact:
 * x+ = Phi x + Gamma [u; 1], Phi = expm(A_r h), Gamma = int_0^h expm(A_r s) ds [B_r, e_r].
 * With R > 1 the switching function is sampled at LTI_SUBDIVISIONS points of each step; a
 * sign change of the distance to the region's edges is located on the exact solution (Brent's
 * method, to near machine precision, on its local Taylor series truncated far below rounding,
 * or on the augmented exponential for a long sub-interval), the state there computed exactly,
 * and the step continues in the region the motion enters, which the switching
 * function's rate decides (the systems agree on the edges: the vector field is continuous).
 * A switch and its return both inside one sub-interval (a graze shorter than h / 8) is not seen.
 *
 * The outputs y (linear) and q (quadratic) are those of the current state and the inputs in
 * force, in the region they lie in, so an output with direct feedthrough follows a new input at
 * once. The same system also answers a host that integrates it itself: the state derivative of
 * the inputs as they are (not held), and the exact partial derivatives of every output and state
 * derivative (the current region's A, B, C, D, and the quadratic outputs' gradients at the
 * current point). There is no physics and no FMI here: the matrices come from a model file
 * (format version LTI_FORMAT_VERSION, in lti_core.c; written by gustfmu_native.model_file)
 * and the FMI glue (fmi_instance.c, fmi2_glue.c, fmi3_glue.c) maps value references onto this core.
 *
 * The stored realisation may be balanced: x = S x' with S = diag(scale), powers of two;
 * the core steps x' and shows x (the scaling is exact, so every value is the unbalanced
 * system's to the last bit).
 */
#ifndef LTI_CORE_H
#define LTI_CORE_H

#include <stddef.h>

/* The model file's first line: LTI_FORMAT_NAME LTI_FORMAT_VERSION (gustfmu_native.model_file reads both here). */
#define LTI_FORMAT_NAME "gustfmu-lti"
#define LTI_FORMAT_VERSION 4
#define LTI_CACHE_SIZE 12
#define LTI_NAME_SIZE 64
/* The points of a step the switching function is sampled at; the most switches in one step. */
#define LTI_SUBDIVISIONS 8
#define LTI_MAX_SWITCHES 64

typedef void *(*lti_allocate)(size_t count, size_t size);
typedef void (*lti_release)(void *memory);

typedef struct {
    double *A, *B, *e;          /* row major: n x n, n x m, n */
    double *C, *D, *y0;         /* p x n, p x m, p */
    double *Cq, *Dq, *q0, *kq;  /* nq x n, nq x m, nq, nq */
    double norm;                /* ||A||_inf, computed at load */
} LtiRegion;

typedef struct {
    int n;              /* states */
    int m;              /* inputs */
    int p;              /* linear outputs */
    int nq;             /* quadratic outputs */
    int nc;             /* constants (Real or Boolean) */
    int ns;             /* state variables with value references: 0, or n (states, then their derivatives) */
    int nregions;       /* R >= 1 */
    int affine;         /* some e_r is not zero: a step's operand is [x; u; 1], else [x; u] */
    LtiRegion *region;          /* R */
    double *switch_row;         /* n + m: s = c x' + d u */
    double *edges;              /* R - 1, ascending */
    double *scale;              /* n: x = scale * x' (powers of two) */
    double *u_start;            /* m */
    double *constants;          /* nc values */
    int *boolean;               /* nc: 1 where the constant is a Boolean */
    char (*input_names)[LTI_NAME_SIZE];
    char token[128];            /* the GUID or instantiation token the model file belongs to */
    char warning[1024];         /* to log at initialisation when not empty */
} LtiModel;

typedef struct {
    double h;           /* step size; 0: unused */
    int region;
    double *M;          /* n x w: [Phi, Gamma] of the region, w = n + m (+ 1 if affine) */
    double *rows;       /* LTI_SUBDIVISIONS x w: the switching function at the step's sub-points (R > 1) */
} LtiStepMatrix;

typedef struct {
    lti_allocate allocate;
    lti_release release;
    LtiModel model;
    double *x;          /* n: the state at the current point */
    double *u;          /* m + 1: the inputs in force, then 1 */
    int region;         /* of the current point */
    double *operand;    /* w: [x; u (; 1)] of a step */
    double *work;       /* scratch for expm */
    double *scratch;    /* scratch of the switching step */
    LtiStepMatrix cache[LTI_CACHE_SIZE];
    int cache_next;
} LtiSystem;

/* Read the model file at path into sys (allocates); NULL on success, else what went wrong
   (a file of another format version is refused with a message naming both versions). */
const char *lti_load(LtiSystem *sys, const char *path, lti_allocate allocate, lti_release release);
void lti_free(LtiSystem *sys);
/* Back to rest: x = 0, u = the inputs' start values. */
void lti_reset(LtiSystem *sys);
/* The longest step the FMI glue lets the core take [s]: gustfmu_contract.interface.MAX_STEP_SIZE. */
#define LTI_MAX_STEP 1e6
/* Advance the state over a step h with the inputs held; 0 on success, -1 (state kept) if the
   step's transition is not finite: a step so long that the exponential overflows; -2 (state
   kept) if the motion switches regions more than LTI_MAX_SWITCHES times in the step. */
int lti_step(LtiSystem *sys, double h);
/* The region of the current state and inputs (on an edge: the one the motion enters). */
int lti_region(const LtiSystem *sys);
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
 *     constants (Real or Boolean, in the file's order) .. m+p+nq+nc-1,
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

/* Snapshots of the state for FMU state get/set: the glue's time and mode, the region, then x' and u. */
size_t lti_snapshot_size(const LtiSystem *sys);  /* in doubles */
void lti_save(const LtiSystem *sys, double time, int mode, double *snapshot);
void lti_restore(LtiSystem *sys, const double *snapshot, double *time, int *mode);

/* Serialised snapshots, layout version LTI_STATE_VERSION (gustfmu_native.saved_state reads and
 * writes it; both take the numbers here), in the host's byte order:
 *
 *     5 unsigned int   LTI_STATE_MAGIC, LTI_STATE_VERSION, n, m, R
 *     3 + n + m double time, mode, region (0 .. R - 1, in the order of the switching function's
 *                      intervals), x (n, UNBALANCED: the model's own states), u (m, the inputs in force)
 *
 * The states are stored as the model defines them, not in the file's balanced coordinates, so a
 * state serialised by one model deserialises into any model of the same layout (n, m, R): the same
 * system at other constants, e.g. the section at another airspeed (the region carried only decides
 * on an edge; the core classifies the state before every step and output). */
#define LTI_STATE_MAGIC 0x4c544953u /* "SITL" in memory on a little-endian host */
#define LTI_STATE_VERSION 2
size_t lti_serialized_size(const LtiSystem *sys);
void lti_serialize(const LtiSystem *sys, const double *snapshot, unsigned char *bytes);
/* 0 on success, -1 for a wrong size, -2 for a state of another layout version or another (n, m, R). */
int lti_deserialize(const LtiSystem *sys, const unsigned char *bytes, size_t size, double *snapshot);

#endif
