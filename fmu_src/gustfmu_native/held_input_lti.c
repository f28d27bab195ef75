/*
 * A generic FMI 2.0 co-simulation FMU: a linear time-invariant system
 *
 *     dx/dt = A x + B u,   y = C x + D u,   q_i = k_i y_{j_i}^2 / 2
 *
 * with one input u held constant over each communication step and advanced
 * exactly: x+ = Phi x + Gamma u with Phi = expm(A h), Gamma = int_0^h expm(A s) ds B,
 * both read off expm([[A, B], [0, 0]] h). The step matrices of the last few step
 * sizes are kept, so variable communication steps work and a constant step costs
 * one matrix exponential in all.
 *
 * There is no physics here. The matrices, the variable layout, the values of the
 * parameters frozen into them and an optional warning come from the file
 * resources/lti_model.txt, which the gustfmu package writes at export time from
 * its physics package (gustfmu.native_export). The model description lists the
 * variables; their value references are:
 *
 *     Real 0                input u (w_G)
 *     Real 1 .. p           linear outputs y
 *     Real p+1 .. p+nq      quadratic outputs q (strain energies)
 *     Real p+nq+1 ..        frozen parameters (constants)
 *     Boolean 0 ..          frozen options (constants)
 *
 * Needs libc and libm only. Compile with: cc -shared -fPIC -O2 -I. held_input_lti.c -lm
 */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define CACHE_SIZE 4
#define STEP_RTOL 1e-9
#define STATE_MAGIC 0x4c544931u /* "LTI1" */
#define MESSAGE_SIZE 2048

typedef struct {
    int n;              /* states */
    int p;              /* linear outputs */
    int nq;             /* quadratic outputs */
    int nr;             /* real constants */
    int nb;             /* boolean constants */
    double *A, *B, *C, *D;  /* row major: n x n, n, p x n, p */
    int *q_index;       /* output index of each quadratic output */
    double *q_gain;     /* its gain k */
    double *real_constants;
    int *bool_constants;
    char guid[128];
    char warning[1024]; /* logged at initialisation when not empty */
} Model;

typedef struct {
    double h;           /* step size; 0: unused */
    double *M;          /* (n + p) x (n + 1): [[Phi, Gamma], [C Phi, C Gamma + D]] */
} StepMatrix;

typedef enum { INSTANTIATED, INITIALIZING, STEPPING, TERMINATED } Mode;

typedef struct {
    double time;
    double u;
    Mode mode;
    double data[1];     /* x (n) then y (p); allocated to size */
} Snapshot;

typedef struct {
    fmi2CallbackFunctions cb;
    char *name;
    fmi2Boolean logging;
    Model model;
    Mode mode;
    double time;
    double u;
    double *xy;         /* x (n) then y (p): the current communication point */
    double *operand;    /* [x; u] */
    StepMatrix cache[CACHE_SIZE];
    int cache_next;
    double *work;       /* scratch for expm */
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

/* ------------------------------------------------------------ linear algebra */
static void matmul(int n, int m, int k, const double *X, const double *Y, double *Z)
{   /* Z (n x k) = X (n x m) Y (m x k), row major */
    int i, j, l;
    for (i = 0; i < n; i++)
        for (j = 0; j < k; j++) {
            double s = 0.0;
            for (l = 0; l < m; l++) s += X[i * m + l] * Y[l * k + j];
            Z[i * k + j] = s;
        }
}

static int solve(int n, double *Dm, double *X)
{   /* X := Dm^-1 X (both n x n), Gaussian elimination with partial pivoting; Dm destroyed */
    int i, j, k;
    for (k = 0; k < n; k++) {
        int piv = k;
        double best = fabs(Dm[k * n + k]);
        for (i = k + 1; i < n; i++)
            if (fabs(Dm[i * n + k]) > best) { best = fabs(Dm[i * n + k]); piv = i; }
        if (best == 0.0) return -1;
        if (piv != k)
            for (j = 0; j < n; j++) {
                double t = Dm[k * n + j]; Dm[k * n + j] = Dm[piv * n + j]; Dm[piv * n + j] = t;
                t = X[k * n + j]; X[k * n + j] = X[piv * n + j]; X[piv * n + j] = t;
            }
        for (i = k + 1; i < n; i++) {
            double f = Dm[i * n + k] / Dm[k * n + k];
            if (f == 0.0) continue;
            for (j = k; j < n; j++) Dm[i * n + j] -= f * Dm[k * n + j];
            for (j = 0; j < n; j++) X[i * n + j] -= f * X[k * n + j];
        }
    }
    for (k = n - 1; k >= 0; k--)
        for (j = 0; j < n; j++) {
            double s = X[k * n + j];
            for (i = k + 1; i < n; i++) s -= Dm[k * n + i] * X[i * n + j];
            X[k * n + j] = s / Dm[k * n + k];
        }
    return 0;
}

static int expm(int n, const double *A, double *E, double *work)
{   /* E = exp(A): scaling to ||A||_1 <= 1/2, [6/6] Pade approximant, squaring.
       work: 4 n^2 doubles. The Pade error at norm 1/2 is below 1e-16. */
    static const double c[7] = {1.0, 0.5, 5.0 / 44.0, 1.0 / 66.0, 1.0 / 792.0, 1.0 / 15840.0, 1.0 / 665280.0};
    double *X = work, *P = work + n * n, *N = work + 2 * n * n, *Dm = work + 3 * n * n;
    double norm = 0.0, scale;
    int i, j, k, s = 0, nn = n * n;
    for (j = 0; j < n; j++) {
        double col = 0.0;
        for (i = 0; i < n; i++) col += fabs(A[i * n + j]);
        if (col > norm) norm = col;
    }
    if (norm > 0.5) s = (int)ceil(log2(norm / 0.5));
    scale = ldexp(1.0, -s);
    for (i = 0; i < nn; i++) X[i] = A[i] * scale;
    for (i = 0; i < nn; i++) { N[i] = 0.0; Dm[i] = 0.0; P[i] = 0.0; }
    for (i = 0; i < n; i++) { N[i * n + i] = 1.0; Dm[i * n + i] = 1.0; P[i * n + i] = 1.0; }
    for (k = 1; k <= 6; k++) {          /* P = X^k */
        matmul(n, n, n, P, X, E);
        memcpy(P, E, sizeof(double) * nn);
        for (i = 0; i < nn; i++) {
            N[i] += c[k] * P[i];
            Dm[i] += ((k % 2) ? -c[k] : c[k]) * P[i];
        }
    }
    if (solve(n, Dm, N) != 0) return -1;   /* N := Dm^-1 N */
    for (k = 0; k < s; k++) {
        matmul(n, n, n, N, N, E);
        memcpy(N, E, sizeof(double) * nn);
    }
    memcpy(E, N, sizeof(double) * nn);
    return 0;
}

static const double *step_matrix(Instance *inst, double h)
{   /* the cached step matrix for step size h, computed if new */
    const Model *m = &inst->model;
    int n = m->n, p = m->p, a = n + 1, i, j, l;
    StepMatrix *slot;
    double *aug, *E;
    for (i = 0; i < CACHE_SIZE; i++) {
        double k = inst->cache[i].h;
        if (k > 0.0 && fabs(k - h) <= STEP_RTOL * fmax(k, h)) return inst->cache[i].M;
    }
    slot = &inst->cache[inst->cache_next];
    inst->cache_next = (inst->cache_next + 1) % CACHE_SIZE;
    aug = inst->work + 4 * a * a;
    E = aug + a * a;
    memset(aug, 0, sizeof(double) * a * a);
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) aug[i * a + j] = m->A[i * n + j] * h;
        aug[i * a + n] = m->B[i] * h;
    }
    if (expm(a, aug, E, inst->work) != 0) return NULL;
    for (i = 0; i < n; i++)            /* [Phi, Gamma] */
        for (j = 0; j < a; j++) slot->M[i * a + j] = E[i * a + j];
    for (i = 0; i < p; i++)            /* [C Phi, C Gamma + D] */
        for (j = 0; j < a; j++) {
            double s = (j == n) ? m->D[i] : 0.0;
            for (l = 0; l < n; l++) s += m->C[i * n + l] * E[l * a + j];
            slot->M[(n + i) * a + j] = s;
        }
    slot->h = h;
    return slot->M;
}

/* ---------------------------------------------------------------- model file */
static int read_doubles(FILE *f, const char *key, int count, double *out)
{
    char word[64];
    int i;
    if (fscanf(f, "%63s", word) != 1 || strcmp(word, key) != 0) return -1;
    for (i = 0; i < count; i++)
        if (fscanf(f, "%lf", &out[i]) != 1) return -1;
    return 0;
}

static int read_count(FILE *f, const char *key, int *out)
{
    char word[64];
    if (fscanf(f, "%63s %d", word, out) != 2 || strcmp(word, key) != 0 || *out < 0 || *out > 100000) return -1;
    return 0;
}

static void free_model(const fmi2CallbackFunctions *cb, Model *m)
{
    cb->freeMemory(m->A); cb->freeMemory(m->B); cb->freeMemory(m->C); cb->freeMemory(m->D);
    cb->freeMemory(m->q_index); cb->freeMemory(m->q_gain);
    cb->freeMemory(m->real_constants); cb->freeMemory(m->bool_constants);
    memset(m, 0, sizeof *m);
}

static const char *load_model(const fmi2CallbackFunctions *cb, const char *path, Model *m)
{   /* returns NULL on success, else what went wrong */
    FILE *f = fopen(path, "r");
    char word[64];
    int version, i, n, p;
    if (f == NULL) return "cannot open the model file";
    memset(m, 0, sizeof *m);
    if (fscanf(f, "%63s %d", word, &version) != 2 || strcmp(word, "gustfmu-lti") != 0 || version != 1) goto bad;
    if (fscanf(f, "%63s %127s", word, m->guid) != 2 || strcmp(word, "guid") != 0) goto bad;
    if (read_count(f, "states", &m->n) || read_count(f, "outputs", &m->p) || read_count(f, "quadratic", &m->nq) ||
        read_count(f, "real_constants", &m->nr) || read_count(f, "boolean_constants", &m->nb) || m->n < 1)
        goto bad;
    n = m->n; p = m->p;
    m->A = cb->allocateMemory((size_t)n * n, sizeof(double));
    m->B = cb->allocateMemory((size_t)n, sizeof(double));
    m->C = cb->allocateMemory((size_t)p * n + 1, sizeof(double));
    m->D = cb->allocateMemory((size_t)p + 1, sizeof(double));
    m->q_index = cb->allocateMemory((size_t)m->nq + 1, sizeof(int));
    m->q_gain = cb->allocateMemory((size_t)m->nq + 1, sizeof(double));
    m->real_constants = cb->allocateMemory((size_t)m->nr + 1, sizeof(double));
    m->bool_constants = cb->allocateMemory((size_t)m->nb + 1, sizeof(int));
    if (!m->A || !m->B || !m->C || !m->D || !m->q_index || !m->q_gain || !m->real_constants || !m->bool_constants)
        goto bad;
    if (read_doubles(f, "A", n * n, m->A) || read_doubles(f, "B", n, m->B) ||
        read_doubles(f, "C", p * n, m->C) || read_doubles(f, "D", p, m->D))
        goto bad;
    if (fscanf(f, "%63s", word) != 1 || strcmp(word, "q") != 0) goto bad;
    for (i = 0; i < m->nq; i++)
        if (fscanf(f, "%d %lf", &m->q_index[i], &m->q_gain[i]) != 2 || m->q_index[i] < 0 || m->q_index[i] >= p) goto bad;
    if (read_doubles(f, "r", m->nr, m->real_constants)) goto bad;
    if (fscanf(f, "%63s", word) != 1 || strcmp(word, "b") != 0) goto bad;
    for (i = 0; i < m->nb; i++)
        if (fscanf(f, "%d", &m->bool_constants[i]) != 1) goto bad;
    if (fscanf(f, "%63s", word) != 1 || strcmp(word, "warning") != 0) goto bad;
    if (fgets(m->warning, sizeof m->warning, f) == NULL) m->warning[0] = '\0';
    {   /* trim: the rest of the line after one blank */
        size_t len = strlen(m->warning);
        while (len > 0 && (m->warning[len - 1] == '\n' || m->warning[len - 1] == '\r')) m->warning[--len] = '\0';
        if (m->warning[0] == ' ') memmove(m->warning, m->warning + 1, len);
        if (strcmp(m->warning, "-") == 0) m->warning[0] = '\0';
    }
    fclose(f);
    return NULL;
bad:
    fclose(f);
    free_model(cb, m);
    return "malformed model file";
}

static void resource_path(const char *location, char *out, size_t size)
{   /* file:///a%20b/resources -> /a b/resources/lti_model.txt */
    const char *s = location ? location : "";
    size_t k = 0;
    if (strncmp(s, "file://", 7) == 0) s += 7;
    else if (strncmp(s, "file:", 5) == 0) s += 5;
    if (strncmp(s, "localhost/", 10) == 0) s += 9;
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
    int i;
    fmi2CallbackFreeMemory release = inst->cb.freeMemory;
    for (i = 0; i < CACHE_SIZE; i++) release(inst->cache[i].M);
    release(inst->xy); release(inst->operand); release(inst->work);
    free_model(&inst->cb, &inst->model);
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
    int i, n, p, a;
    (void)visible;
    if (functions == NULL || functions->allocateMemory == NULL || functions->freeMemory == NULL) return NULL;
    inst = functions->allocateMemory(1, sizeof(Instance));
    if (inst == NULL) return NULL;
    inst->cb = *functions;
    inst->logging = loggingOn;
    inst->name = functions->allocateMemory(strlen(instanceName ? instanceName : "") + 1, 1);
    if (inst->name) strcpy(inst->name, instanceName ? instanceName : "");
    if (fmuType != fmi2CoSimulation) {
        log_message(inst, fmi2Error, "logStatusError", "only co-simulation is supported");
        free_instance(inst);
        return NULL;
    }
    resource_path(fmuResourceLocation, path, sizeof path);
    problem = load_model(functions, path, &inst->model);
    if (problem != NULL) {
        log_message(inst, fmi2Error, "logStatusError", "%s: %s", path, problem);
        free_instance(inst);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, inst->model.guid) != 0) {
        log_message(inst, fmi2Error, "logStatusError", "GUID %s does not match the model file's %s",
                    fmuGUID ? fmuGUID : "(null)", inst->model.guid);
        free_instance(inst);
        return NULL;
    }
    n = inst->model.n; p = inst->model.p; a = n + 1;
    inst->xy = functions->allocateMemory((size_t)(n + p), sizeof(double));
    inst->operand = functions->allocateMemory((size_t)a, sizeof(double));
    inst->work = functions->allocateMemory((size_t)6 * a * a, sizeof(double));
    for (i = 0; i < CACHE_SIZE; i++) inst->cache[i].M = functions->allocateMemory((size_t)(n + p) * a, sizeof(double));
    if (!inst->xy || !inst->operand || !inst->work || !inst->cache[CACHE_SIZE - 1].M) {
        free_instance(inst);
        return NULL;
    }
    inst->mode = INSTANTIATED;
    log_message(inst, fmi2OK, "logAll", "instantiated: %d states, %d outputs", n, p);
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    if (c != NULL) free_instance((Instance *)c);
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
    if (inst->model.warning[0]) log_message(inst, fmi2Warning, "logStatusWarning", "%s", inst->model.warning);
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
    memset(inst->xy, 0, sizeof(double) * (inst->model.n + inst->model.p));
    inst->u = 0.0;
    inst->time = 0.0;
    inst->mode = INSTANTIATED;
    return fmi2OK;
}

static int real_count(const Model *m) { return 1 + m->p + m->nq + m->nr; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    const Model *m = &inst->model;
    const double *y = inst->xy + m->n;
    size_t i;
    for (i = 0; i < nvr; i++) {
        unsigned r = vr[i];
        if (r == 0) value[i] = inst->u;
        else if (r <= (unsigned)m->p) value[i] = y[r - 1];
        else if (r <= (unsigned)(m->p + m->nq)) {
            int q = (int)r - 1 - m->p;
            double v = y[m->q_index[q]];
            value[i] = 0.5 * m->q_gain[q] * v * v;
        } else if (r < (unsigned)real_count(m)) value[i] = m->real_constants[r - 1 - m->p - m->nq];
        else {
            log_message(inst, fmi2Error, "logStatusError", "Get Real is not allowed for value reference %u", r);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vr[i] != 0) {
            log_message(inst, fmi2Error, "logStatusError",
                        "Set Real is not allowed for value reference %u: only the input w_G (0) can be set; "
                        "parameters are frozen at export (gustfmu export-native --set NAME=VALUE)", vr[i]);
            return fmi2Error;
        }
        inst->u = value[i]; /* checked at the next step */
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    Instance *inst = (Instance *)c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= (unsigned)inst->model.nb) {
            log_message(inst, fmi2Error, "logStatusError", "Get Boolean is not allowed for value reference %u", vr[i]);
            return fmi2Error;
        }
        value[i] = inst->model.bool_constants[vr[i]] ? fmi2True : fmi2False;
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
static size_t snapshot_size(const Model *m) { return sizeof(Snapshot) + sizeof(double) * (size_t)(m->n + m->p); }

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    Instance *inst = (Instance *)c;
    const Model *m = &inst->model;
    Snapshot *s = (*state != NULL) ? (Snapshot *)*state : inst->cb.allocateMemory(1, snapshot_size(m));
    if (s == NULL) return fmi2Error;
    s->time = inst->time;
    s->u = inst->u;
    s->mode = inst->mode;
    memcpy(s->data, inst->xy, sizeof(double) * (size_t)(m->n + m->p));
    *state = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    Instance *inst = (Instance *)c;
    const Snapshot *s = (const Snapshot *)state;
    if (s == NULL) return fmi2Error;
    inst->time = s->time;
    inst->u = s->u;
    inst->mode = s->mode;
    memcpy(inst->xy, s->data, sizeof(double) * (size_t)(inst->model.n + inst->model.p));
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

/* serialised: magic, n, p (unsigned each), then the snapshot's doubles: time, u, mode, x, y */
static size_t serialized_size(const Model *m) { return 3 * sizeof(unsigned) + sizeof(double) * (size_t)(3 + m->n + m->p); }

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    (void)state;
    *size = serialized_size(&((Instance *)c)->model);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte serializedState[], size_t size)
{
    Instance *inst = (Instance *)c;
    const Model *m = &inst->model;
    const Snapshot *s = (const Snapshot *)state;
    unsigned head[3] = {STATE_MAGIC, (unsigned)m->n, (unsigned)m->p};
    double scalars[3];
    if (s == NULL || size < serialized_size(m)) {
        log_message(inst, fmi2Error, "logStatusError", "serialisation buffer of %lu bytes is too small", (unsigned long)size);
        return fmi2Error;
    }
    scalars[0] = s->time; scalars[1] = s->u; scalars[2] = (double)s->mode;
    memcpy(serializedState, head, sizeof head);
    memcpy(serializedState + sizeof head, scalars, sizeof scalars);
    memcpy(serializedState + sizeof head + sizeof scalars, s->data, sizeof(double) * (size_t)(m->n + m->p));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *state)
{
    Instance *inst = (Instance *)c;
    const Model *m = &inst->model;
    unsigned head[3];
    double scalars[3];
    Snapshot *s;
    if (size != serialized_size(m)) {
        log_message(inst, fmi2Error, "logStatusError", "serialised state has %lu bytes, expected %lu",
                    (unsigned long)size, (unsigned long)serialized_size(m));
        return fmi2Error;
    }
    memcpy(head, serializedState, sizeof head);
    if (head[0] != STATE_MAGIC || head[1] != (unsigned)m->n || head[2] != (unsigned)m->p) {
        log_message(inst, fmi2Error, "logStatusError", "serialised state belongs to another model");
        return fmi2Error;
    }
    s = (*state != NULL) ? (Snapshot *)*state : inst->cb.allocateMemory(1, snapshot_size(m));
    if (s == NULL) return fmi2Error;
    memcpy(scalars, serializedState + sizeof head, sizeof scalars);
    s->time = scalars[0]; s->u = scalars[1]; s->mode = (Mode)(int)scalars[2];
    memcpy(s->data, serializedState + sizeof head + sizeof scalars, sizeof(double) * (size_t)(m->n + m->p));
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
    log_message((Instance *)c, fmi2Error, "logStatusError", "the input is held over each step: input derivatives are not supported");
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
    const Model *m = &inst->model;
    const double *M;
    double h = communicationStepSize;
    int i, j, n = m->n, rows = m->n + m->p, a = m->n + 1;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (inst->mode != STEPPING) {
        log_message(inst, fmi2Error, "logStatusError", "fmi2DoStep is allowed only after fmi2ExitInitializationMode");
        return fmi2Error;
    }
    if (!isfinite(inst->u)) {
        log_message(inst, fmi2Discard, "logStatusDiscard",
                    "input w_G = %g at t = %.17g s is not finite: step discarded, state kept", inst->u,
                    currentCommunicationPoint);
        return fmi2Discard;
    }
    if (!(h > 0.0) || !isfinite(h)) {
        log_message(inst, fmi2Error, "logStatusError", "communication step size %g at t = %g s must be > 0", h,
                    currentCommunicationPoint);
        return fmi2Error;
    }
    M = step_matrix(inst, h);
    if (M == NULL) {
        log_message(inst, fmi2Error, "logStatusError", "the matrix exponential for step %g failed", h);
        return fmi2Error;
    }
    memcpy(inst->operand, inst->xy, sizeof(double) * n);
    inst->operand[n] = inst->u;
    for (i = 0; i < rows; i++) {
        double s = 0.0;
        for (j = 0; j < a; j++) s += M[i * a + j] * inst->operand[j];
        inst->xy[i] = s;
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
