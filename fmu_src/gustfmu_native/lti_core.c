/*
 * The generic linear-system core of the native FMUs (see lti_core.h): linear algebra,
 * the matrix exponential, the step matrices and the model file. No FMI here.
 *
 * Model file (text, whitespace separated; written by gustfmu.native_export):
 *
 *     gustfmu-lti 3
 *     token <GUID or instantiation token>
 *     states n  inputs m  outputs p  quadratic nq  real_constants nr  boolean_constants nb  state_variables ns
 *     input_names <m names>
 *     A <n*n>  B <n*m>  C <p*n>  D <p*m>  Cq <nq*n>  Dq <nq*m>  kq <nq>  scale <n>
 *     u_start <m>  r <nr>  b <nb: 0 or 1>
 *     warning <rest of the line, or ->
 *
 * Needs libc and libm only.
 */

#include "lti_core.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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
    if (!isfinite(norm)) return -1;      /* A h overflowed: a step far too long */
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

static const double *step_matrix(LtiSystem *sys, double h)
{   /* the cached [Phi, Gamma] for step size h, computed if new. Each input's column of
       Gamma comes from its own expm([[A, b_j], [0, 0]] h), Phi from the first: an input
       held at zero then changes nothing in the others' results (as gustfmu_physics.lti). */
    const LtiModel *md = &sys->model;
    int n = md->n, m = md->m, a = n + 1, w = n + m, i, j, col;
    LtiStepMatrix *slot;
    double *aug, *E;
    for (i = 0; i < LTI_CACHE_SIZE; i++) {
        double k = sys->cache[i].h;
        if (k > 0.0 && fabs(k - h) <= 1e-9 * fmax(k, h)) return sys->cache[i].M;
    }
    slot = &sys->cache[sys->cache_next];
    sys->cache_next = (sys->cache_next + 1) % LTI_CACHE_SIZE;
    slot->h = 0.0; /* free until it holds a finite matrix for h */
    aug = sys->work + 4 * a * a;
    E = aug + a * a;
    for (col = 0; col < m; col++) {
        memset(aug, 0, sizeof(double) * a * a);
        for (i = 0; i < n; i++) {
            for (j = 0; j < n; j++) aug[i * a + j] = md->A[i * n + j] * h;
            aug[i * a + n] = md->B[i * m + col] * h;
        }
        if (expm(a, aug, E, sys->work) != 0) return NULL;
        for (i = 0; i < n; i++) {
            if (col == 0)
                for (j = 0; j < n; j++) slot->M[i * w + j] = E[i * a + j];
            slot->M[i * w + n + col] = E[i * a + n];
        }
    }
    for (i = 0; i < n * w; i++)
        if (!isfinite(slot->M[i])) return NULL; /* so long a step that the exponential overflows */
    slot->h = h;
    return slot->M;
}

int lti_step(LtiSystem *sys, double h)
{
    const LtiModel *md = &sys->model;
    const double *M = step_matrix(sys, h);
    int i, j, n = md->n, w = md->n + md->m;
    if (M == NULL) return -1;
    memcpy(sys->operand, sys->x, sizeof(double) * n);
    memcpy(sys->operand + n, sys->u, sizeof(double) * md->m);
    for (i = 0; i < n; i++) {
        double s = 0.0;
        for (j = 0; j < w; j++) s += M[i * w + j] * sys->operand[j];
        sys->x[i] = s;
    }
    return 0;
}

static double row_value(const double *Cr, const double *Dr, const LtiSystem *sys)
{   /* only the inputs an output depends on take part: 0 * NaN would spoil the others */
    double s = 0.0;
    int j;
    for (j = 0; j < sys->model.n; j++) s += Cr[j] * sys->x[j];
    for (j = 0; j < sys->model.m; j++)
        if (Dr[j] != 0.0) s += Dr[j] * sys->u[j];
    return s;
}

double lti_output(const LtiSystem *sys, int i)
{
    const LtiModel *md = &sys->model;
    return row_value(md->C + (size_t)i * md->n, md->D + (size_t)i * md->m, sys);
}

double lti_quadratic(const LtiSystem *sys, int i)
{
    const LtiModel *md = &sys->model;
    double d = row_value(md->Cq + (size_t)i * md->n, md->Dq + (size_t)i * md->m, sys);
    return 0.5 * md->kq[i] * d * d;
}

/* ------------------------------------------------- continuous time, partials */
void lti_get_states(const LtiSystem *sys, double *x)
{
    int i;
    for (i = 0; i < sys->model.n; i++) x[i] = sys->model.scale[i] * sys->x[i];
}

void lti_set_states(LtiSystem *sys, const double *x)
{
    int i;
    for (i = 0; i < sys->model.n; i++) sys->x[i] = x[i] / sys->model.scale[i];
}

static double derivative(const LtiSystem *sys, int i)
{   /* (A x + B u)_i, unbalanced: scale_i (A' x' + B' u)_i */
    const LtiModel *md = &sys->model;
    return md->scale[i] * row_value(md->A + (size_t)i * md->n, md->B + (size_t)i * md->m, sys);
}

void lti_derivatives(const LtiSystem *sys, double *dx)
{
    int i;
    for (i = 0; i < sys->model.n; i++) dx[i] = derivative(sys, i);
}

int lti_partial(const LtiSystem *sys, unsigned unknown, unsigned known, double *value)
{   /* with x = S x': d/dx_j = (d/dx'_j) / s_j, and a state derivative is s_i times the balanced one */
    const LtiModel *md = &sys->model;
    unsigned m = (unsigned)md->m, p = (unsigned)md->p, nq = (unsigned)md->nq, ns = (unsigned)md->ns;
    unsigned states = m + p + nq + (unsigned)(md->nr + md->nb);
    const double *Cr, *Dr;
    double factor = 1.0;
    int j;
    if (known < m) j = -1 - (int)known;                               /* input j: -1 - j */
    else if (known >= states && known < states + ns) j = (int)(known - states);
    else return -2;
    if (unknown >= m && unknown < m + p) {
        Cr = md->C + (size_t)(unknown - m) * md->n; Dr = md->D + (size_t)(unknown - m) * md->m;
    } else if (unknown >= m + p && unknown < m + p + nq) {
        int i = (int)(unknown - m - p);
        Cr = md->Cq + (size_t)i * md->n; Dr = md->Dq + (size_t)i * md->m;
        factor = md->kq[i] * row_value(Cr, Dr, sys);                  /* d(k d^2 / 2) = k d dd */
    } else if (unknown >= states + ns && unknown < states + 2 * ns) {
        int i = (int)(unknown - states - ns);
        Cr = md->A + (size_t)i * md->n; Dr = md->B + (size_t)i * md->m;
        factor = md->scale[i];
    } else {
        return -1;
    }
    *value = j < 0 ? factor * Dr[-1 - j] : factor * Cr[j] / md->scale[j];
    return 0;
}

int lti_bad_input(const LtiSystem *sys)
{
    int j;
    for (j = 0; j < sys->model.m; j++)
        if (!isfinite(sys->u[j])) return j;
    return -1;
}

/* ---------------------------------------------------------- value references */
static unsigned first_state(const LtiModel *md) { return (unsigned)(md->m + md->p + md->nq + md->nr + md->nb); }

unsigned lti_variable_count(const LtiSystem *sys) { return first_state(&sys->model) + 2u * (unsigned)sys->model.ns; }

int lti_get_real(const LtiSystem *sys, unsigned vr, double *value)
{
    const LtiModel *md = &sys->model;
    unsigned m = (unsigned)md->m, p = (unsigned)md->p, nq = (unsigned)md->nq, nr = (unsigned)md->nr;
    unsigned states = first_state(md), ns = (unsigned)md->ns;
    if (vr < m) *value = sys->u[vr];
    else if (vr < m + p) *value = lti_output(sys, (int)(vr - m));
    else if (vr < m + p + nq) *value = lti_quadratic(sys, (int)(vr - m - p));
    else if (vr < m + p + nq + nr) *value = md->real_constants[vr - m - p - nq];
    else if (vr >= states && vr < states + ns) *value = md->scale[vr - states] * sys->x[vr - states];
    else if (vr >= states + ns && vr < states + 2 * ns) *value = derivative(sys, (int)(vr - states - ns));
    else return -1;
    return 0;
}

int lti_settable(const LtiSystem *sys, unsigned vr)
{
    unsigned states = first_state(&sys->model);
    if (vr < (unsigned)sys->model.m) return 1;
    return vr >= states && vr < states + (unsigned)sys->model.ns ? 2 : 0;
}

int lti_set_state(LtiSystem *sys, unsigned vr, double value)
{
    unsigned states = first_state(&sys->model);
    if (lti_settable(sys, vr) != 2) return -1;
    sys->x[vr - states] = value / sys->model.scale[vr - states];
    return 0;
}

int lti_set_input(LtiSystem *sys, unsigned vr, double value)
{
    if (vr >= (unsigned)sys->model.m) return -1;
    sys->u[vr] = value; /* checked at the next step */
    return 0;
}

int lti_get_boolean(const LtiSystem *sys, unsigned vr, int *value)
{
    const LtiModel *md = &sys->model;
    unsigned base = first_state(md) - (unsigned)md->nb;
    if (vr < base || vr >= base + (unsigned)md->nb) return -1;
    *value = md->bool_constants[vr - base] != 0;
    return 0;
}

/* ------------------------------------------------------------------ snapshots */
#define LTI_STATE_MAGIC 0x4c544932u /* "LTI2" */

size_t lti_snapshot_size(const LtiSystem *sys) { return (size_t)(2 + sys->model.n + sys->model.m); }

void lti_save(const LtiSystem *sys, double time, int mode, double *snapshot)
{
    snapshot[0] = time;
    snapshot[1] = (double)mode;
    memcpy(snapshot + 2, sys->x, sizeof(double) * (size_t)sys->model.n);
    memcpy(snapshot + 2 + sys->model.n, sys->u, sizeof(double) * (size_t)sys->model.m);
}

void lti_restore(LtiSystem *sys, const double *snapshot, double *time, int *mode)
{
    *time = snapshot[0];
    *mode = (int)snapshot[1];
    memcpy(sys->x, snapshot + 2, sizeof(double) * (size_t)sys->model.n);
    memcpy(sys->u, snapshot + 2 + sys->model.n, sizeof(double) * (size_t)sys->model.m);
}

size_t lti_serialized_size(const LtiSystem *sys) { return 3 * sizeof(unsigned) + sizeof(double) * lti_snapshot_size(sys); }

void lti_serialize(const LtiSystem *sys, const double *snapshot, unsigned char *bytes)
{
    unsigned head[3];
    head[0] = LTI_STATE_MAGIC; head[1] = (unsigned)sys->model.n; head[2] = (unsigned)sys->model.m;
    memcpy(bytes, head, sizeof head);
    memcpy(bytes + sizeof head, snapshot, sizeof(double) * lti_snapshot_size(sys));
}

int lti_deserialize(const LtiSystem *sys, const unsigned char *bytes, size_t size, double *snapshot)
{
    unsigned head[3];
    if (size != lti_serialized_size(sys)) return -1;
    memcpy(head, bytes, sizeof head);
    if (head[0] != LTI_STATE_MAGIC || head[1] != (unsigned)sys->model.n || head[2] != (unsigned)sys->model.m) return -2;
    memcpy(snapshot, bytes + sizeof head, sizeof(double) * lti_snapshot_size(sys));
    return 0;
}

void lti_reset(LtiSystem *sys)
{
    memset(sys->x, 0, sizeof(double) * sys->model.n);
    memcpy(sys->u, sys->model.u_start, sizeof(double) * sys->model.m);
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
{   /* at most 4096: the products of two counts stay far inside an int */
    char word[64];
    if (fscanf(f, "%63s %d", word, out) != 2 || strcmp(word, key) != 0 || *out < 0 || *out > 4096) return -1;
    return 0;
}

void lti_free(LtiSystem *sys)
{
    LtiModel *md = &sys->model;
    int i;
    if (sys->release == NULL) return;
    for (i = 0; i < LTI_CACHE_SIZE; i++) sys->release(sys->cache[i].M);
    sys->release(sys->x); sys->release(sys->u); sys->release(sys->operand); sys->release(sys->work);
    sys->release(md->A); sys->release(md->B); sys->release(md->C); sys->release(md->D);
    sys->release(md->Cq); sys->release(md->Dq); sys->release(md->kq); sys->release(md->scale); sys->release(md->u_start);
    sys->release(md->real_constants); sys->release(md->bool_constants); sys->release(md->input_names);
    memset(sys, 0, sizeof *sys);
}

const char *lti_load(LtiSystem *sys, const char *path, lti_allocate allocate, lti_release release)
{
    FILE *f = fopen(path, "r");
    LtiModel *md = &sys->model;
    char word[64];
    int version, i, n, m, p, nq, a;
    memset(sys, 0, sizeof *sys);
    sys->allocate = allocate;
    sys->release = release;
    if (f == NULL) return "cannot open the model file";
    if (fscanf(f, "%63s %d", word, &version) != 2 || strcmp(word, "gustfmu-lti") != 0 || version != 3) goto bad;
    if (fscanf(f, "%63s %127s", word, md->token) != 2 || strcmp(word, "token") != 0) goto bad;
    if (read_count(f, "states", &md->n) || read_count(f, "inputs", &md->m) || read_count(f, "outputs", &md->p) ||
        read_count(f, "quadratic", &md->nq) || read_count(f, "real_constants", &md->nr) ||
        read_count(f, "boolean_constants", &md->nb) || read_count(f, "state_variables", &md->ns) || md->n < 1 ||
        (md->ns != 0 && md->ns != md->n))
        goto bad;
    n = md->n; m = md->m; p = md->p; nq = md->nq; a = n + 1;
    /* +1 everywhere: no zero-size requests */
    md->A = allocate((size_t)n * n, sizeof(double));
    md->B = allocate((size_t)n * m + 1, sizeof(double));
    md->C = allocate((size_t)p * n + 1, sizeof(double));
    md->D = allocate((size_t)p * m + 1, sizeof(double));
    md->Cq = allocate((size_t)nq * n + 1, sizeof(double));
    md->Dq = allocate((size_t)nq * m + 1, sizeof(double));
    md->kq = allocate((size_t)nq + 1, sizeof(double));
    md->scale = allocate((size_t)n, sizeof(double));
    md->u_start = allocate((size_t)m + 1, sizeof(double));
    md->real_constants = allocate((size_t)md->nr + 1, sizeof(double));
    md->bool_constants = allocate((size_t)md->nb + 1, sizeof(int));
    md->input_names = allocate((size_t)m + 1, LTI_NAME_SIZE);
    sys->x = allocate((size_t)n, sizeof(double));
    sys->u = allocate((size_t)m + 1, sizeof(double));
    sys->operand = allocate((size_t)(n + m), sizeof(double));
    sys->work = allocate((size_t)6 * a * a, sizeof(double));
    for (i = 0; i < LTI_CACHE_SIZE; i++) sys->cache[i].M = allocate((size_t)n * (n + m), sizeof(double));
    if (!md->A || !md->B || !md->C || !md->D || !md->Cq || !md->Dq || !md->kq || !md->scale || !md->u_start ||
        !md->real_constants || !md->bool_constants || !md->input_names || !sys->x || !sys->u || !sys->operand ||
        !sys->work)
        goto bad;
    for (i = 0; i < LTI_CACHE_SIZE; i++)
        if (!sys->cache[i].M) goto bad;
    if (fscanf(f, "%63s", word) != 1 || strcmp(word, "input_names") != 0) goto bad;
    for (i = 0; i < m; i++)
        if (fscanf(f, "%63s", md->input_names[i]) != 1) goto bad;
    if (read_doubles(f, "A", n * n, md->A) || read_doubles(f, "B", n * m, md->B) ||
        read_doubles(f, "C", p * n, md->C) || read_doubles(f, "D", p * m, md->D) ||
        read_doubles(f, "Cq", nq * n, md->Cq) || read_doubles(f, "Dq", nq * m, md->Dq) ||
        read_doubles(f, "kq", nq, md->kq) || read_doubles(f, "scale", n, md->scale) ||
        read_doubles(f, "u_start", m, md->u_start) ||
        read_doubles(f, "r", md->nr, md->real_constants))
        goto bad;
    for (i = 0; i < n; i++)
        if (!(md->scale[i] > 0.0) || !isfinite(md->scale[i])) goto bad;
    if (fscanf(f, "%63s", word) != 1 || strcmp(word, "b") != 0) goto bad;
    for (i = 0; i < md->nb; i++)
        if (fscanf(f, "%d", &md->bool_constants[i]) != 1) goto bad;
    if (fscanf(f, "%63s", word) != 1 || strcmp(word, "warning") != 0) goto bad;
    if (fgets(md->warning, sizeof md->warning, f) == NULL) md->warning[0] = '\0';
    {   /* trim: the rest of the line after one blank */
        size_t len = strlen(md->warning);
        while (len > 0 && (md->warning[len - 1] == '\n' || md->warning[len - 1] == '\r')) md->warning[--len] = '\0';
        if (md->warning[0] == ' ') memmove(md->warning, md->warning + 1, len);
        if (strcmp(md->warning, "-") == 0) md->warning[0] = '\0';
    }
    fclose(f);
    lti_reset(sys);
    return NULL;
bad:
    fclose(f);
    lti_free(sys);
    return "malformed model file";
}
