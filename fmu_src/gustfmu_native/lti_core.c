/*
 * The generic piecewise-linear core of the native FMUs (see lti_core.h): linear algebra,
 * the matrix exponential, the step matrices, the switches and the model file. No FMI here.
 *
 * Model file, format version LTI_FORMAT_VERSION (text, whitespace separated; written by
 * gustfmu_native.model_file, the one place in Python that knows this layout):
 *
 *     gustfmu-lti 4
 *     token <GUID or instantiation token>
 *     states n  inputs m  outputs p  quadratic nq  constants nc  state_variables ns  regions R
 *     input_names <m names>
 *     scale <n>  u_start <m>
 *     constant_values <nc pairs: R <value> or B <0 or 1>>
 *     switch <n + m>  edges <R - 1, ascending>
 *     region 0  A <n*n>  B <n*m>  e <n>  C <p*n>  D <p*m>  y0 <p>  Cq <nq*n>  Dq <nq*m>  q0 <nq>  kq <nq>
 *     region 1  ...  (R regions, in the order of the switching function's intervals)
 *     warning <rest of the line, or ->
 *
 * Needs libc and libm only.
 */

#include "lti_core.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define LTI_STRING(x) #x
#define LTI_VERSION_TEXT(x) LTI_STRING(x)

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

static int width(const LtiModel *md) { return md->n + md->m + md->affine; }

static void held_matrices(const LtiSystem *sys, const LtiRegion *rg, double h, double *M)
{   /* [Phi, Gamma] (n x w) of region rg for a step h. Each input's column of Gamma (and the
       constant's) comes from its own expm([[A, b_j], [0, 0]] h), Phi from the first: an input
       held at zero then changes nothing in the others' results (as gustfmu_physics.lti). */
    const LtiModel *md = &sys->model;
    int n = md->n, m = md->m, a = n + 1, w = width(md), i, j, col;
    double *aug = sys->work + 4 * a * a, *E = aug + a * a;
    for (col = 0; col < w - n; col++) {
        memset(aug, 0, sizeof(double) * a * a);
        for (i = 0; i < n; i++) {
            for (j = 0; j < n; j++) aug[i * a + j] = rg->A[i * n + j] * h;
            aug[i * a + n] = (col < m ? rg->B[i * m + col] : rg->e[i]) * h;
        }
        if (expm(a, aug, E, sys->work) != 0) { M[0] = NAN; return; }
        for (i = 0; i < n; i++) {
            if (col == 0)
                for (j = 0; j < n; j++) M[i * w + j] = E[i * a + j];
            M[i * w + n + col] = E[i * a + n];
        }
    }
}

static void switching_rows(const LtiSystem *sys, const double *Ms, double *rows)
{   /* rows[k] . [x; u; 1] = s at the sub-point (k + 1) h / LTI_SUBDIVISIONS, from the sub-step's
       [Phi_s, Gamma_s] = Ms: x_k = P_k x + G_k v, P_k = Phi_s^k, G_k = sum_{i<k} Phi_s^i Gamma_s */
    const LtiModel *md = &sys->model;
    int n = md->n, w = width(md), i, j, k;
    double *cx = sys->scratch, *next = cx + w; /* c P_k, then c G_k */
    double *cv = next + w;
    memcpy(cx, md->switch_row, sizeof(double) * n);
    memset(cv, 0, sizeof(double) * (w - n));
    for (k = 0; k < LTI_SUBDIVISIONS; k++) {
        double *row = rows + (size_t)k * w;
        for (j = 0; j < w - n; j++) {   /* c G_{k+1} = c G_k + c P_k Gamma_s */
            double s = 0.0;
            for (i = 0; i < n; i++) s += cx[i] * Ms[i * w + n + j];
            cv[j] += s;
        }
        for (j = 0; j < n; j++) {       /* c P_{k+1} = c P_k Phi_s */
            double s = 0.0;
            for (i = 0; i < n; i++) s += cx[i] * Ms[i * w + j];
            next[j] = s;
        }
        memcpy(cx, next, sizeof(double) * n);
        memcpy(row, cx, sizeof(double) * n);
        for (j = 0; j < w - n; j++) row[n + j] = cv[j] + (j < md->m ? md->switch_row[n + j] : 0.0);
    }
}

static const LtiStepMatrix *step_matrix(LtiSystem *sys, int region, double h)
{   /* the cached step data of region for step size h, computed if new */
    const LtiModel *md = &sys->model;
    int n = md->n, w = width(md), i;
    LtiStepMatrix *slot;
    for (i = 0; i < LTI_CACHE_SIZE; i++) {
        double k = sys->cache[i].h;
        if (k > 0.0 && sys->cache[i].region == region && fabs(k - h) <= 1e-9 * fmax(k, h)) return &sys->cache[i];
    }
    slot = &sys->cache[sys->cache_next];
    sys->cache_next = (sys->cache_next + 1) % LTI_CACHE_SIZE;
    slot->h = 0.0; /* free until it holds a finite matrix for h */
    slot->region = region;
    held_matrices(sys, &md->region[region], h, slot->M);
    for (i = 0; i < n * w; i++)
        if (!isfinite(slot->M[i])) return NULL; /* so long a step that the exponential overflows */
    if (md->nregions > 1) {
        double *Ms = sys->scratch + 3 * w;
        held_matrices(sys, &md->region[region], h / LTI_SUBDIVISIONS, Ms);
        for (i = 0; i < n * w; i++)
            if (!isfinite(Ms[i])) return NULL;
        switching_rows(sys, Ms, slot->rows);
    }
    slot->h = h;
    return slot;
}

static void multiply(int n, int w, const double *M, const double *v, double *out)
{   /* out (n) = M (n x w) v */
    int i, j;
    for (i = 0; i < n; i++) {
        double s = 0.0;
        for (j = 0; j < w; j++) s += M[i * w + j] * v[j];
        out[i] = s;
    }
}

/* ------------------------------------------------------------------- regions */
static double switching_value(const LtiSystem *sys, const double *x)
{   /* s = c x' + d u; an input the switching function does not depend on takes no part */
    const LtiModel *md = &sys->model;
    double s = 0.0;
    int j;
    for (j = 0; j < md->n; j++) s += md->switch_row[j] * x[j];
    for (j = 0; j < md->m; j++)
        if (md->switch_row[md->n + j] != 0.0) s += md->switch_row[md->n + j] * sys->u[j];
    return s;
}

static double inside(const LtiModel *md, int r, double s)
{   /* the distance of s into region r's interval: >= 0 inside, 0 on its edges */
    double d = INFINITY;
    if (r > 0) d = s - md->edges[r - 1];
    if (r < md->nregions - 1) d = fmin(d, md->edges[r] - s);
    return d;
}

static int entered(const LtiSystem *sys, int r, const double *x)
{   /* the region the motion enters at the edge nearest x from region r: the vector field is
       continuous there, so the switching function's rate in r says which way it goes */
    const LtiModel *md = &sys->model;
    const LtiRegion *rg = &md->region[r];
    int n = md->n, m = md->m, i, j, k = 0;
    double s = switching_value(sys, x), rate = 0.0;
    for (i = 1; i < md->nregions - 1; i++)
        if (fabs(s - md->edges[i]) < fabs(s - md->edges[k])) k = i;
    for (i = 0; i < n; i++) {
        double dx = rg->e[i];
        for (j = 0; j < n; j++) dx += rg->A[i * n + j] * x[j];
        for (j = 0; j < m; j++) dx += rg->B[i * m + j] * sys->u[j];
        rate += md->switch_row[i] * dx;
    }
    if (rate > 0.0) return k + 1;
    if (rate < 0.0) return k;
    if (r == k || r == k + 1) return r;
    return s > md->edges[k] ? k + 1 : k;
}

static int classify(const LtiSystem *sys, const double *x, int previous)
{   /* the region whose open interval holds s; on an edge, the one entered from previous */
    const LtiModel *md = &sys->model;
    double s;
    int k;
    if (md->nregions == 1) return 0;
    s = switching_value(sys, x);
    for (k = 0; k < md->nregions; k++) {
        double d = inside(md, k, s);
        if (d > 0.0) return k;
        if (d == 0.0) return entered(sys, previous, x);
    }
    return previous; /* s is NaN */
}

int lti_region(const LtiSystem *sys) { return classify(sys, sys->x, sys->region); }

static int transition(LtiSystem *sys, int r, double s, double *E)
{   /* E = expm([[A, B u + e], [0, 0]] s) of region r, the inputs held: the exact transition of
       [x; 1] over s ((n + 1) x (n + 1)); 0 on success */
    const LtiModel *md = &sys->model;
    const LtiRegion *rg = &md->region[r];
    int n = md->n, m = md->m, a = n + 1, i, j;
    double *aug = sys->work + 4 * a * a;
    memset(aug, 0, sizeof(double) * a * a);
    for (i = 0; i < n; i++) {
        double b = rg->e[i];
        for (j = 0; j < m; j++) b += rg->B[i * m + j] * sys->u[j];
        for (j = 0; j < n; j++) aug[i * a + j] = rg->A[i * n + j] * s;
        aug[i * a + n] = b * s;
    }
    return expm(a, aug, E, sys->work);
}

static void advance(int n, const double *E, const double *x0, double *x)
{   /* x = the state part of E [x0; 1] */
    int a = n + 1, i, j;
    for (i = 0; i < n; i++) {
        double v = E[i * a + n];
        for (j = 0; j < n; j++) v += E[i * a + j] * x0[j];
        x[i] = v;
    }
}

static void segment(LtiSystem *sys, int r, const double *x0, double s, double *x)
{   /* x = the exact state after s in region r from x0, the inputs held (x0 and x apart) */
    int n = sys->model.n, i;
    double *E = sys->work + 5 * (n + 1) * (n + 1);
    if (s <= 0.0) { memcpy(x, x0, sizeof(double) * n); return; }
    if (transition(sys, r, s, E) != 0) { for (i = 0; i < n; i++) x[i] = NAN; return; }
    advance(n, E, x0, x);
}

/* Where a sign change is bracketed in a sub-interval of length L from x0, the exact solution
 * there is x0 + sum_k w_k theta^k, theta = t / L, w_k = (A L)^(k-1) (A x0 + B u + e) L / k!
 * (the Taylor series of the exponential, convergent for every L); with ||A L|| <= 1/2 a few
 * terms reach far below rounding, and the root search evaluates a polynomial instead of an
 * exponential. Longer sub-intervals take one exponential per evaluation. */
#define SERIES_TERMS 24

typedef struct {
    LtiSystem *sys;
    int r;
    const double *x0;   /* the state at the bracket's left end */
    double *x;          /* the state at the last evaluation (exponentials), or NULL (series) */
    double L;           /* the bracket's length */
    double s0;          /* the switching function at x0 */
    const double *g;    /* c w_k, k = 1 .. terms */
    int terms;
} Bracket;

static int expand(LtiSystem *sys, int r, const double *x0, double L, double *w, double *g)
{   /* w (terms x n) and g = c w of the series above; the number of terms, 0 if ||A L|| > 1/2 */
    const LtiModel *md = &sys->model;
    const LtiRegion *rg = &md->region[r];
    int n = md->n, m = md->m, i, j, k;
    double nu = rg->norm * L, bound = 1.0;
    if (!(nu <= 0.5)) return 0;
    for (k = 1; k <= SERIES_TERMS; k++) {
        double *wk = w + (size_t)(k - 1) * n;
        for (i = 0; i < n; i++) {
            double v = 0.0;
            if (k == 1) {
                v = rg->e[i];
                for (j = 0; j < m; j++) v += rg->B[i * m + j] * sys->u[j];
                for (j = 0; j < n; j++) v += rg->A[i * n + j] * x0[j];
            } else {
                for (j = 0; j < n; j++) v += rg->A[i * n + j] * wk[j - n];
            }
            wk[i] = v * L / k;
        }
        g[k - 1] = 0.0;
        for (i = 0; i < n; i++) g[k - 1] += md->switch_row[i] * wk[i];
        bound *= nu / (k + 1);   /* the rest beyond term k: at most 2 ||w_1|| nu^k / (k + 1)! */
        if (bound <= 1e-18) return k;
    }
    return SERIES_TERMS;
}

static double bracket_value(Bracket *b, double t)
{   /* region r's distance to its edges at t into the bracket */
    const LtiModel *md = &b->sys->model;
    double v = 0.0, theta = t / b->L;
    int k;
    if (b->x != NULL) {
        segment(b->sys, b->r, b->x0, t, b->x);
        return inside(md, b->r, switching_value(b->sys, b->x));
    }
    for (k = b->terms; k >= 1; k--) v = theta * (b->g[k - 1] + v);
    return inside(md, b->r, b->s0 + v);
}

static double locate(Bracket *br, double fa, double fb, double tol)
{   /* the root in (0, L) of bracket_value, fa > 0 > fb at the ends: Brent's method (zeroin,
       Brent 1973, ch. 4), to 2 eps |t| + tol */
    double a = 0.0, b = br->L, c = a, fc = fa, d = b - a, e = d;
    for (;;) {
        double tol1, xm, p, q, rr, s;
        if (fabs(fc) < fabs(fb)) { a = b; b = c; c = a; fa = fb; fb = fc; fc = fa; }
        tol1 = 2.0 * DBL_EPSILON * fabs(b) + 0.5 * tol;
        xm = 0.5 * (c - b);
        if (fabs(xm) <= tol1 || fb == 0.0) return b;
        if (fabs(e) < tol1 || fabs(fa) <= fabs(fb)) {
            d = e = xm;                                     /* bisection */
        } else {
            s = fb / fa;
            if (a == c) { p = 2.0 * xm * s; q = 1.0 - s; }   /* secant */
            else {                                          /* inverse quadratic interpolation */
                q = fa / fc; rr = fb / fc;
                p = s * (2.0 * xm * q * (q - rr) - (b - a) * (rr - 1.0));
                q = (q - 1.0) * (rr - 1.0) * (s - 1.0);
            }
            if (p > 0.0) q = -q; else p = -p;
            s = e; e = d;
            if (2.0 * p < 3.0 * xm * q - fabs(tol1 * q) && p < fabs(0.5 * s * q)) d = p / q;
            else d = e = xm;
        }
        a = b; fa = fb;
        b += fabs(d) > tol1 ? d : (xm > 0.0 ? tol1 : -tol1);
        fb = bracket_value(br, b);
        if ((fb > 0.0 && fc > 0.0) || (fb <= 0.0 && fc <= 0.0)) { c = a; fc = fa; d = e = b - a; }
    }
}

static int switching_step(LtiSystem *sys, double h, int r)
{   /* a step with switches (as gustfmu_physics.freeplay.FreeplayStepper): the switching function
       sampled at LTI_SUBDIVISIONS points of what remains of the step, each sign change located
       by Brent's method on the exact solution, the motion continued in the region entered */
    const LtiModel *md = &sys->model;
    int n = md->n, a = n + 1, w = width(md), switches = 0, stalled = 0, j;
    double remaining = h, tol = 1e-15 * fmax(h, 1.0);
    double *base = sys->scratch + 3 * w + n * w, *x = base, *samples = x + a, *trial = samples + (size_t)(LTI_SUBDIVISIONS + 1) * a;
    double *E = trial + a; /* the transition over one sub-interval */
    double *series = E + a * a, *g = series + (size_t)SERIES_TERMS * n; /* a bracket's series */
    double values[LTI_SUBDIVISIONS + 1], times[LTI_SUBDIVISIONS + 1];
    memcpy(x, sys->x, sizeof(double) * n);
    for (;;) {
        int first = -1;
        double s;
        /* samples[j]: the state at times[j] = remaining j / LTI_SUBDIVISIONS, each from the last
           by the one transition over remaining / LTI_SUBDIVISIONS */
        if (transition(sys, r, remaining / LTI_SUBDIVISIONS, E) != 0) return -1;
        times[0] = 0.0;
        memcpy(samples, x, sizeof(double) * n);
        values[0] = inside(md, r, switching_value(sys, x));
        for (j = 1; j <= LTI_SUBDIVISIONS && first < 0; j++) {
            double *sample = samples + (size_t)j * a;
            times[j] = remaining * j / LTI_SUBDIVISIONS;
            advance(n, E, sample - a, sample);
            if (!isfinite(sample[0])) return -1;
            values[j] = inside(md, r, switching_value(sys, sample));
            if (values[j] < 0.0) first = j;
        }
        if (first < 0) {
            memcpy(sys->x, samples + (size_t)LTI_SUBDIVISIONS * a, sizeof(double) * n);
            sys->region = r;
            return 0;
        }
        if (values[first - 1] > 0.0) {
            Bracket br;
            double t;
            br.sys = sys; br.r = r; br.x0 = samples + (size_t)(first - 1) * a; br.L = times[first] - times[first - 1];
            br.s0 = switching_value(sys, br.x0); br.g = g;
            br.terms = expand(sys, r, br.x0, br.L, series, g);
            br.x = br.terms > 0 ? NULL : trial;
            t = locate(&br, values[first - 1], values[first], tol);
            s = times[first - 1] + t;
            if (br.terms > 0) {  /* the state at the root from the same series */
                double theta = t / br.L;
                for (j = 0; j < n; j++) {
                    double v = 0.0;
                    int k;
                    for (k = br.terms; k >= 1; k--) v = theta * (series[(size_t)(k - 1) * n + j] + v);
                    x[j] = br.x0[j] + v;
                }
            } else {
                segment(sys, r, br.x0, t, x);
            }
        } else if (first == 1 && stalled) {
            /* a graze: the motion touches the edge and leaves each region at once; continue in the
               region the rate points into, over the first sub-interval */
            s = times[1];
            memcpy(x, samples + a, sizeof(double) * n);
        } else {
            s = times[first - 1];
            memcpy(x, samples + (size_t)(first - 1) * a, sizeof(double) * n);
        }
        remaining -= s;
        stalled = s == 0.0;
        r = entered(sys, r, x);
        if (++switches > LTI_MAX_SWITCHES) return -2;
        if (remaining <= 0.0) {
            memcpy(sys->x, x, sizeof(double) * n);
            sys->region = r;
            return 0;
        }
    }
}

int lti_step(LtiSystem *sys, double h)
{
    const LtiModel *md = &sys->model;
    int i, n = md->n, w = width(md), r = lti_region(sys);
    const LtiStepMatrix *step = step_matrix(sys, r, h);
    if (step == NULL) return -1;
    memcpy(sys->operand, sys->x, sizeof(double) * n);
    memcpy(sys->operand + n, sys->u, sizeof(double) * (w - n)); /* u[m] is 1 */
    if (md->nregions > 1) {
        for (i = 0; i < LTI_SUBDIVISIONS; i++) {
            double s = 0.0;
            int j;
            for (j = 0; j < w; j++) s += step->rows[(size_t)i * w + j] * sys->operand[j];
            if (!(inside(md, r, s) >= 0.0)) return switching_step(sys, h, r);
        }
        sys->region = r;
    }
    multiply(n, w, step->M, sys->operand, sys->x);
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

static const LtiRegion *current(const LtiSystem *sys) { return &sys->model.region[lti_region(sys)]; }

static double output(const LtiSystem *sys, const LtiRegion *rg, int i)
{
    const LtiModel *md = &sys->model;
    double s = row_value(rg->C + (size_t)i * md->n, rg->D + (size_t)i * md->m, sys);
    return rg->y0[i] != 0.0 ? s + rg->y0[i] : s;
}

static double deflection(const LtiSystem *sys, const LtiRegion *rg, int i)
{   /* the quadratic output's square root, up to its factor */
    const LtiModel *md = &sys->model;
    double d = row_value(rg->Cq + (size_t)i * md->n, rg->Dq + (size_t)i * md->m, sys);
    return rg->q0[i] != 0.0 ? d + rg->q0[i] : d;
}

double lti_output(const LtiSystem *sys, int i) { return output(sys, current(sys), i); }

double lti_quadratic(const LtiSystem *sys, int i)
{
    const LtiRegion *rg = current(sys);
    double d = deflection(sys, rg, i);
    return 0.5 * rg->kq[i] * d * d;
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

static double derivative(const LtiSystem *sys, const LtiRegion *rg, int i)
{   /* (A x + B u + e)_i, unbalanced: scale_i (A' x' + B' u + e')_i */
    const LtiModel *md = &sys->model;
    double s = row_value(rg->A + (size_t)i * md->n, rg->B + (size_t)i * md->m, sys);
    return md->scale[i] * (rg->e[i] != 0.0 ? s + rg->e[i] : s);
}

void lti_derivatives(const LtiSystem *sys, double *dx)
{
    const LtiRegion *rg = current(sys);
    int i;
    for (i = 0; i < sys->model.n; i++) dx[i] = derivative(sys, rg, i);
}

int lti_partial(const LtiSystem *sys, unsigned unknown, unsigned known, double *value)
{   /* with x = S x': d/dx_j = (d/dx'_j) / s_j, and a state derivative is s_i times the balanced one */
    const LtiModel *md = &sys->model;
    const LtiRegion *rg = current(sys);
    unsigned m = (unsigned)md->m, p = (unsigned)md->p, nq = (unsigned)md->nq, ns = (unsigned)md->ns;
    unsigned states = m + p + nq + (unsigned)md->nc;
    const double *Cr, *Dr;
    double factor = 1.0;
    int j;
    if (known < m) j = -1 - (int)known;                               /* input j: -1 - j */
    else if (known >= states && known < states + ns) j = (int)(known - states);
    else return -2;
    if (unknown >= m && unknown < m + p) {
        Cr = rg->C + (size_t)(unknown - m) * md->n; Dr = rg->D + (size_t)(unknown - m) * md->m;
    } else if (unknown >= m + p && unknown < m + p + nq) {
        int i = (int)(unknown - m - p);
        Cr = rg->Cq + (size_t)i * md->n; Dr = rg->Dq + (size_t)i * md->m;
        factor = rg->kq[i] * deflection(sys, rg, i);                  /* d(k d^2 / 2) = k d dd */
    } else if (unknown >= states + ns && unknown < states + 2 * ns) {
        int i = (int)(unknown - states - ns);
        Cr = rg->A + (size_t)i * md->n; Dr = rg->B + (size_t)i * md->m;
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
static unsigned first_state(const LtiModel *md) { return (unsigned)(md->m + md->p + md->nq + md->nc); }

unsigned lti_variable_count(const LtiSystem *sys) { return first_state(&sys->model) + 2u * (unsigned)sys->model.ns; }

int lti_get_real(const LtiSystem *sys, unsigned vr, double *value)
{
    const LtiModel *md = &sys->model;
    unsigned m = (unsigned)md->m, p = (unsigned)md->p, nq = (unsigned)md->nq;
    unsigned states = first_state(md), ns = (unsigned)md->ns;
    if (vr < m) *value = sys->u[vr];
    else if (vr < m + p) *value = lti_output(sys, (int)(vr - m));
    else if (vr < m + p + nq) *value = lti_quadratic(sys, (int)(vr - m - p));
    else if (vr < states && !md->boolean[vr - m - p - nq]) *value = md->constants[vr - m - p - nq];
    else if (vr >= states && vr < states + ns) *value = md->scale[vr - states] * sys->x[vr - states];
    else if (vr >= states + ns && vr < states + 2 * ns) *value = derivative(sys, current(sys), (int)(vr - states - ns));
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
    unsigned base = first_state(md) - (unsigned)md->nc;
    if (vr < base || vr >= base + (unsigned)md->nc || !md->boolean[vr - base]) return -1;
    *value = md->constants[vr - base] != 0.0;
    return 0;
}

/* ------------------------------------------------------------------ snapshots */
#define LTI_STATE_HEAD 5 /* unsigned ints: magic, version, n, m, R */

size_t lti_snapshot_size(const LtiSystem *sys) { return (size_t)(3 + sys->model.n + sys->model.m); }

void lti_save(const LtiSystem *sys, double time, int mode, double *snapshot)
{
    snapshot[0] = time;
    snapshot[1] = (double)mode;
    snapshot[2] = (double)sys->region;
    memcpy(snapshot + 3, sys->x, sizeof(double) * (size_t)sys->model.n);
    memcpy(snapshot + 3 + sys->model.n, sys->u, sizeof(double) * (size_t)sys->model.m);
}

void lti_restore(LtiSystem *sys, const double *snapshot, double *time, int *mode)
{
    int region = (int)snapshot[2];
    *time = snapshot[0];
    *mode = (int)snapshot[1];
    sys->region = region >= 0 && region < sys->model.nregions ? region : 0;
    memcpy(sys->x, snapshot + 3, sizeof(double) * (size_t)sys->model.n);
    memcpy(sys->u, snapshot + 3 + sys->model.n, sizeof(double) * (size_t)sys->model.m);
}

static void state_head(const LtiSystem *sys, unsigned *head)
{
    head[0] = LTI_STATE_MAGIC; head[1] = LTI_STATE_VERSION;
    head[2] = (unsigned)sys->model.n; head[3] = (unsigned)sys->model.m; head[4] = (unsigned)sys->model.nregions;
}

size_t lti_serialized_size(const LtiSystem *sys)
{
    return LTI_STATE_HEAD * sizeof(unsigned) + sizeof(double) * lti_snapshot_size(sys);
}

void lti_serialize(const LtiSystem *sys, const double *snapshot, unsigned char *bytes)
{   /* the states unbalanced, x = scale x' (exact: powers of two) */
    unsigned head[LTI_STATE_HEAD];
    int i, n = sys->model.n;
    state_head(sys, head);
    memcpy(bytes, head, sizeof head);
    bytes += sizeof head;
    memcpy(bytes, snapshot, sizeof(double) * lti_snapshot_size(sys));
    for (i = 0; i < n; i++) {
        double x = sys->model.scale[i] * snapshot[3 + i];
        memcpy(bytes + sizeof(double) * (size_t)(3 + i), &x, sizeof x);
    }
}

int lti_deserialize(const LtiSystem *sys, const unsigned char *bytes, size_t size, double *snapshot)
{   /* back to the balanced states, x' = x / scale */
    unsigned head[LTI_STATE_HEAD], mine[LTI_STATE_HEAD];
    int i;
    if (size != lti_serialized_size(sys)) return -1;
    memcpy(head, bytes, sizeof head);
    state_head(sys, mine);
    if (memcmp(head, mine, sizeof head) != 0) return -2;
    memcpy(snapshot, bytes + sizeof head, sizeof(double) * lti_snapshot_size(sys));
    for (i = 0; i < sys->model.n; i++) snapshot[3 + i] /= sys->model.scale[i];
    return 0;
}

void lti_reset(LtiSystem *sys)
{
    memset(sys->x, 0, sizeof(double) * sys->model.n);
    memcpy(sys->u, sys->model.u_start, sizeof(double) * sys->model.m);
    sys->u[sys->model.m] = 1.0;
    sys->region = 0;
    sys->region = lti_region(sys);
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

static double *vector(LtiSystem *sys, size_t count) { return sys->allocate(count + 1, sizeof(double)); } /* +1: no zero-size requests */

static void free_region(LtiSystem *sys, LtiRegion *rg)
{
    sys->release(rg->A); sys->release(rg->B); sys->release(rg->e); sys->release(rg->C); sys->release(rg->D);
    sys->release(rg->y0); sys->release(rg->Cq); sys->release(rg->Dq); sys->release(rg->q0); sys->release(rg->kq);
}

void lti_free(LtiSystem *sys)
{
    LtiModel *md = &sys->model;
    int i;
    if (sys->release == NULL) return;
    for (i = 0; i < LTI_CACHE_SIZE; i++) { sys->release(sys->cache[i].M); sys->release(sys->cache[i].rows); }
    sys->release(sys->x); sys->release(sys->u); sys->release(sys->operand); sys->release(sys->work);
    sys->release(sys->scratch);
    if (md->region != NULL)
        for (i = 0; i < md->nregions; i++) free_region(sys, &md->region[i]);
    sys->release(md->region); sys->release(md->switch_row); sys->release(md->edges);
    sys->release(md->scale); sys->release(md->u_start);
    sys->release(md->constants); sys->release(md->boolean); sys->release(md->input_names);
    memset(sys, 0, sizeof *sys);
}

static int read_region(LtiSystem *sys, FILE *f, int index, LtiRegion *rg)
{
    const LtiModel *md = &sys->model;
    int n = md->n, m = md->m, p = md->p, nq = md->nq, i, k;
    rg->A = vector(sys, (size_t)n * n); rg->B = vector(sys, (size_t)n * m); rg->e = vector(sys, (size_t)n);
    rg->C = vector(sys, (size_t)p * n); rg->D = vector(sys, (size_t)p * m); rg->y0 = vector(sys, (size_t)p);
    rg->Cq = vector(sys, (size_t)nq * n); rg->Dq = vector(sys, (size_t)nq * m);
    rg->q0 = vector(sys, (size_t)nq); rg->kq = vector(sys, (size_t)nq);
    if (!rg->A || !rg->B || !rg->e || !rg->C || !rg->D || !rg->y0 || !rg->Cq || !rg->Dq || !rg->q0 || !rg->kq) return -1;
    if (read_count(f, "region", &k) || k != index) return -1;
    if (read_doubles(f, "A", n * n, rg->A) || read_doubles(f, "B", n * m, rg->B) || read_doubles(f, "e", n, rg->e) ||
        read_doubles(f, "C", p * n, rg->C) || read_doubles(f, "D", p * m, rg->D) || read_doubles(f, "y0", p, rg->y0) ||
        read_doubles(f, "Cq", nq * n, rg->Cq) || read_doubles(f, "Dq", nq * m, rg->Dq) ||
        read_doubles(f, "q0", nq, rg->q0) || read_doubles(f, "kq", nq, rg->kq))
        return -1;
    for (i = 0; i < n; i++) {
        double row = 0.0;
        int j;
        for (j = 0; j < n; j++) row += fabs(rg->A[i * n + j]);
        if (row > rg->norm) rg->norm = row;
        if (rg->e[i] != 0.0) sys->model.affine = 1;
    }
    return 0;
}

static int read_constants(FILE *f, LtiModel *md)
{
    char word[64], kind[8];
    int i;
    if (fscanf(f, "%63s", word) != 1 || strcmp(word, "constant_values") != 0) return -1;
    for (i = 0; i < md->nc; i++) {
        if (fscanf(f, "%7s %lf", kind, &md->constants[i]) != 2) return -1;
        if (strcmp(kind, "B") == 0) md->boolean[i] = 1;
        else if (strcmp(kind, "R") != 0) return -1;
    }
    return 0;
}

const char *lti_load(LtiSystem *sys, const char *path, lti_allocate allocate, lti_release release)
{
    static const char *wrong_version = "not a model file of format " LTI_FORMAT_NAME " version "
        LTI_VERSION_TEXT(LTI_FORMAT_VERSION) ", the version this FMU's core reads (export the FMU again)";
    FILE *f = fopen(path, "r");
    LtiModel *md = &sys->model;
    char word[64];
    const char *problem = "malformed model file";
    int version, i, n, m, a, w;
    memset(sys, 0, sizeof *sys);
    sys->allocate = allocate;
    sys->release = release;
    if (f == NULL) return "cannot open the model file";
    if (fscanf(f, "%63s %d", word, &version) != 2 || strcmp(word, LTI_FORMAT_NAME) != 0 || version != LTI_FORMAT_VERSION) {
        problem = wrong_version;
        goto bad;
    }
    if (fscanf(f, "%63s %127s", word, md->token) != 2 || strcmp(word, "token") != 0) goto bad;
    if (read_count(f, "states", &md->n) || read_count(f, "inputs", &md->m) || read_count(f, "outputs", &md->p) ||
        read_count(f, "quadratic", &md->nq) || read_count(f, "constants", &md->nc) ||
        read_count(f, "state_variables", &md->ns) || read_count(f, "regions", &md->nregions) || md->n < 1 ||
        (md->ns != 0 && md->ns != md->n) || md->nregions < 1 || md->nregions > 64)
        goto bad;
    n = md->n; m = md->m; a = n + 1;
    md->region = allocate((size_t)md->nregions, sizeof(LtiRegion));
    md->switch_row = vector(sys, (size_t)(n + m));
    md->edges = vector(sys, (size_t)md->nregions);
    md->scale = allocate((size_t)n, sizeof(double));
    md->u_start = vector(sys, (size_t)m);
    md->constants = vector(sys, (size_t)md->nc);
    md->boolean = allocate((size_t)md->nc + 1, sizeof(int));
    md->input_names = allocate((size_t)m + 1, LTI_NAME_SIZE);
    if (!md->region || !md->switch_row || !md->edges || !md->scale || !md->u_start || !md->constants || !md->boolean ||
        !md->input_names)
        goto bad;
    if (fscanf(f, "%63s", word) != 1 || strcmp(word, "input_names") != 0) goto bad;
    for (i = 0; i < m; i++)
        if (fscanf(f, "%63s", md->input_names[i]) != 1) goto bad;
    if (read_doubles(f, "scale", n, md->scale) || read_doubles(f, "u_start", m, md->u_start) || read_constants(f, md) ||
        read_doubles(f, "switch", n + m, md->switch_row) || read_doubles(f, "edges", md->nregions - 1, md->edges))
        goto bad;
    for (i = 0; i < n; i++)
        if (!(md->scale[i] > 0.0) || !isfinite(md->scale[i])) goto bad;
    for (i = 1; i < md->nregions - 1; i++)
        if (!(md->edges[i] > md->edges[i - 1])) goto bad;
    for (i = 0; i < md->nregions; i++)
        if (read_region(sys, f, i, &md->region[i]) != 0) goto bad;
    w = width(md);
    sys->x = allocate((size_t)n, sizeof(double));
    sys->u = vector(sys, (size_t)m);
    sys->operand = allocate((size_t)w, sizeof(double));
    sys->work = allocate((size_t)6 * a * a, sizeof(double));
    /* switching_rows: 3 w; a sub-step's matrix: n w; switching_step: LTI_SUBDIVISIONS + 3 states of a,
       a transition, a x a, and a bracket's series, SERIES_TERMS (n + 1) */
    sys->scratch = allocate((size_t)(3 * w + n * w + (LTI_SUBDIVISIONS + 3 + a) * a + SERIES_TERMS * a),
                            sizeof(double));
    if (!sys->x || !sys->u || !sys->operand || !sys->work || !sys->scratch) goto bad;
    for (i = 0; i < LTI_CACHE_SIZE; i++) {
        sys->cache[i].M = allocate((size_t)n * w, sizeof(double));
        sys->cache[i].rows = allocate((size_t)LTI_SUBDIVISIONS * w, sizeof(double));
        if (!sys->cache[i].M || !sys->cache[i].rows) goto bad;
    }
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
    return problem;
}
