/* A small FMI host for FMI 2.0 and 3.0 FMUs, co-simulation or model exchange, the same source
 * for Linux and Windows (built with MinGW-w64 and run under Wine), to compare a DLL with the
 * Linux binary.
 *
 * Usage: fmi_host VERSION LIBRARY RESOURCES TOKEN FIRST_OUTPUT_VR N_OUTPUTS INPUT.csv [CYCLES]
 *        fmi_host me2|me3 LIBRARY RESOURCES TOKEN FIRST_OUTPUT_VR N_OUTPUTS INPUT.csv N_STATES
 *   VERSION    2 or 3: co-simulation; me2 or me3: model exchange, integrated by the host with
 *              the classical Runge-Kutta method (4 derivative evaluations a step), the inputs
 *              held over each step
 *   RESOURCES  FMI 2.0: the resources URI (file:///...); FMI 3.0: the native resources path
 *   TOKEN      the GUID (2.0) or instantiation token (3.0)
 *   INPUT.csv  one step per line: dt,w_G,beta_c (the inputs have value references 0 and 1)
 *   CYCLES     instantiate, run the input, terminate and free this many times (default 1);
 *              on Linux, the resident memory [MB] after the first and after the last cycle
 *              is printed to stderr as "resident MB: FIRST LAST"
 * Prints the outputs N_OUTPUTS value references from FIRST_OUTPUT_VR on, one line per
 * communication point from t = 0, with %.17g, in the first cycle; exits non-zero when a
 * call fails.
 *
 * Or: fmi_host VERSION LIBRARY RESOURCES TOKEN FIRST_OUTPUT_VR N_OUTPUTS --mistake NAME
 * makes one host mistake that FMI forbids (the table HOST_MISTAKES of
 * tests/test_fmu_contract.py) and prints what the FMU answered: "instance: NULL" or
 * "instance: live", then the case's own line. Exits 0 when the host survived.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
#define LOAD(path) ((void *)LoadLibraryA(path))
#define SYMBOL(lib, name) ((void *)GetProcAddress((HMODULE)(lib), name))
#else
#include <dlfcn.h>
#define LOAD(path) dlopen(path, RTLD_NOW | RTLD_LOCAL)
#define SYMBOL(lib, name) dlsym(lib, name)
#endif

#include "fmi2Functions.h"
#include "fmi3Functions.h"

#define MAX_OUTPUTS 64
#define MAX_STATES 64
#define FIND(type, name) type *name = (type *)SYMBOL(lib, #name); if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }
#define CHECK(call) if ((call) > 1) { fprintf(stderr, "line %d: %s failed\n", __LINE__, #call); return 3; }

static void log2_message(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                         fmi2String message, ...)
{
    (void)env; (void)name;
    fprintf(stderr, "[%d %s] %s\n", (int)status, category, message);
}

static void log3_message(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env;
    fprintf(stderr, "[%d %s] %s\n", (int)status, category, message);
}

static void print_row(const double *y, int n)
{
    int i;
    for (i = 0; i < n; i++) printf(i ? ",%.17g" : "%.17g", y[i]);
    printf("\n");
}

static double resident_mb(void)
{
#ifdef __linux__
    long pages = 0, resident = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (f) {
        if (fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
        fclose(f);
    }
    return resident * 4096.0 / 1e6;
#else
    return 0.0;
#endif
}

/* One cycle of an FMI 2.0 FMU: instantiate, initialise, run the input, terminate, free. */
static int run2(void *lib, char **argv, FILE *in, const unsigned *vr_out, int count, int print)
{
    fmi2CallbackFunctions cb = {log2_message, calloc, free, NULL, NULL};
    fmi2Component c;
    double dt, u[2], y[MAX_OUTPUTS], t = 0.0;
    unsigned vr_in[2] = {0, 1};
    FIND(fmi2InstantiateTYPE, fmi2Instantiate) FIND(fmi2SetupExperimentTYPE, fmi2SetupExperiment)
    FIND(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode)
    FIND(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode) FIND(fmi2SetRealTYPE, fmi2SetReal)
    FIND(fmi2GetRealTYPE, fmi2GetReal) FIND(fmi2DoStepTYPE, fmi2DoStep) FIND(fmi2TerminateTYPE, fmi2Terminate)
    FIND(fmi2FreeInstanceTYPE, fmi2FreeInstance)
    c = fmi2Instantiate("host", fmi2CoSimulation, argv[4], argv[3], &cb, fmi2False, fmi2False);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 4; }
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0))
    CHECK(fmi2EnterInitializationMode(c))
    CHECK(fmi2ExitInitializationMode(c))
    CHECK(fmi2GetReal(c, vr_out, (size_t)count, y))
    if (print) print_row(y, count);
    while (fscanf(in, "%lf,%lf,%lf", &dt, &u[0], &u[1]) == 3) {
        CHECK(fmi2SetReal(c, vr_in, 2, u))
        CHECK(fmi2DoStep(c, t, dt, fmi2True))
        t += dt;
        CHECK(fmi2GetReal(c, vr_out, (size_t)count, y))
        if (print) print_row(y, count);
    }
    CHECK(fmi2Terminate(c))
    fmi2FreeInstance(c);
    return 0;
}

/* One cycle of an FMI 3.0 FMU, as run2. */
static int run3(void *lib, char **argv, FILE *in, const unsigned *vr_out, int count, int print)
{
    fmi3Instance c;
    fmi3Boolean event, terminate, early;
    fmi3Float64 last;
    double dt, u[2], y[MAX_OUTPUTS], t = 0.0;
    unsigned vr_in[2] = {0, 1};
    FIND(fmi3InstantiateCoSimulationTYPE, fmi3InstantiateCoSimulation)
    FIND(fmi3EnterInitializationModeTYPE, fmi3EnterInitializationMode)
    FIND(fmi3ExitInitializationModeTYPE, fmi3ExitInitializationMode) FIND(fmi3SetFloat64TYPE, fmi3SetFloat64)
    FIND(fmi3GetFloat64TYPE, fmi3GetFloat64) FIND(fmi3DoStepTYPE, fmi3DoStep) FIND(fmi3TerminateTYPE, fmi3Terminate)
    FIND(fmi3FreeInstanceTYPE, fmi3FreeInstance)
    c = fmi3InstantiateCoSimulation("host", argv[4], argv[3], fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0,
                                    NULL, log3_message, NULL);
    if (!c) { fprintf(stderr, "fmi3InstantiateCoSimulation failed\n"); return 4; }
    CHECK(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0))
    CHECK(fmi3ExitInitializationMode(c))
    CHECK(fmi3GetFloat64(c, vr_out, (size_t)count, y, (size_t)count))
    if (print) print_row(y, count);
    while (fscanf(in, "%lf,%lf,%lf", &dt, &u[0], &u[1]) == 3) {
        CHECK(fmi3SetFloat64(c, vr_in, 2, u, 2))
        CHECK(fmi3DoStep(c, t, dt, fmi3True, &event, &terminate, &early, &last))
        t += dt;
        CHECK(fmi3GetFloat64(c, vr_out, (size_t)count, y, (size_t)count))
        if (print) print_row(y, count);
    }
    CHECK(fmi3Terminate(c))
    fmi3FreeInstance(c);
    return 0;
}

static int is(const char *a, const char *b) { return strcmp(a, b) == 0; }

/* The instantiation arguments of a mistake: the resources, the instance name, the GUID or token. */
static void mistaken_arguments(const char *mistake, int version, const char **resources, const char **name,
                               const char **token)
{
    if (is(mistake, "null-resources")) *resources = NULL;
    else if (is(mistake, "empty-resources")) *resources = "";
    else if (is(mistake, "missing-resources")) *resources = version == 2 ? "file:///nonexistent/resources" : "/nonexistent/resources/";
    else if (is(mistake, "http-resources")) *resources = "http://localhost/resources/";
    else if (is(mistake, "null-name")) *name = NULL;
    else if (is(mistake, "wrong-token")) *token = "{00000000-0000-0000-0000-000000000000}";
}

/* One host mistake on an FMI 2.0 FMU, after a valid instantiation where the mistake is not in it. */
static int mistake2(void *lib, char **argv, const unsigned *vr_out, int count, const char *mistake)
{
    fmi2CallbackFunctions cb = {log2_message, calloc, free, NULL, NULL};
    const char *resources = argv[3], *name = "host", *token = argv[4];
    fmi2Component c;
    fmi2FMUstate none = NULL;
    double u[2] = {1.0, 0.0}, before[MAX_OUTPUTS], after[MAX_OUTPUTS];
    unsigned vr_in[2] = {0, 1};
    int status;
    FIND(fmi2InstantiateTYPE, fmi2Instantiate) FIND(fmi2SetupExperimentTYPE, fmi2SetupExperiment)
    FIND(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode)
    FIND(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode) FIND(fmi2SetRealTYPE, fmi2SetReal)
    FIND(fmi2GetRealTYPE, fmi2GetReal) FIND(fmi2DoStepTYPE, fmi2DoStep) FIND(fmi2TerminateTYPE, fmi2Terminate)
    FIND(fmi2FreeInstanceTYPE, fmi2FreeInstance) FIND(fmi2FreeFMUstateTYPE, fmi2FreeFMUstate)
    mistaken_arguments(mistake, 2, &resources, &name, &token);
    c = fmi2Instantiate(name, fmi2CoSimulation, token, resources, &cb, fmi2False, fmi2False);
    printf("instance: %s\n", c ? "live" : "NULL");
    if (!c) return 0;
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0))
    CHECK(fmi2EnterInitializationMode(c))
    CHECK(fmi2ExitInitializationMode(c))
    if (is(mistake, "free-null-state")) {
        status = fmi2FreeFMUstate(c, NULL);
        printf("free NULL state: %d %d\n", status, fmi2FreeFMUstate(c, &none));
    } else if (is(mistake, "huge-step")) {
        CHECK(fmi2SetReal(c, vr_in, 2, u))
        CHECK(fmi2DoStep(c, 0.0, 1e-3, fmi2True))
        CHECK(fmi2GetReal(c, vr_out, (size_t)count, before))
        status = fmi2DoStep(c, 1e-3, 1e300, fmi2True);
        CHECK(fmi2GetReal(c, vr_out, (size_t)count, after))
        printf("step 1e300: %d, state kept: %s\n", status, memcmp(before, after, sizeof(double) * count) ? "no" : "yes");
        CHECK(fmi2DoStep(c, 1e-3, 1e-3, fmi2True))  /* and stepping goes on */
    }
    CHECK(fmi2Terminate(c))
    fmi2FreeInstance(c);
    if (is(mistake, "double-free")) {
        fmi2FreeInstance(c);
        printf("freed twice\n");
    }
    return 0;
}

/* One host mistake on an FMI 3.0 FMU, as mistake2. */
static int mistake3(void *lib, char **argv, const unsigned *vr_out, int count, const char *mistake)
{
    const char *resources = argv[3], *name = "host", *token = argv[4];
    fmi3Instance c;
    fmi3FMUState none = NULL;
    fmi3Boolean event, terminate, early;
    fmi3Float64 last;
    double u[2] = {1.0, 0.0}, before[MAX_OUTPUTS], after[MAX_OUTPUTS];
    unsigned vr_in[2] = {0, 1};
    int status;
    FIND(fmi3InstantiateCoSimulationTYPE, fmi3InstantiateCoSimulation)
    FIND(fmi3EnterInitializationModeTYPE, fmi3EnterInitializationMode)
    FIND(fmi3ExitInitializationModeTYPE, fmi3ExitInitializationMode) FIND(fmi3SetFloat64TYPE, fmi3SetFloat64)
    FIND(fmi3GetFloat64TYPE, fmi3GetFloat64) FIND(fmi3DoStepTYPE, fmi3DoStep) FIND(fmi3TerminateTYPE, fmi3Terminate)
    FIND(fmi3FreeInstanceTYPE, fmi3FreeInstance) FIND(fmi3FreeFMUStateTYPE, fmi3FreeFMUState)
    mistaken_arguments(mistake, 3, &resources, &name, &token);
    c = fmi3InstantiateCoSimulation(name, token, resources, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0,
                                    NULL, log3_message, NULL);
    printf("instance: %s\n", c ? "live" : "NULL");
    if (!c) return 0;
    CHECK(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0))
    CHECK(fmi3ExitInitializationMode(c))
    if (is(mistake, "free-null-state")) {
        status = fmi3FreeFMUState(c, NULL);
        printf("free NULL state: %d %d\n", status, fmi3FreeFMUState(c, &none));
    } else if (is(mistake, "huge-step")) {
        CHECK(fmi3SetFloat64(c, vr_in, 2, u, 2))
        CHECK(fmi3DoStep(c, 0.0, 1e-3, fmi3True, &event, &terminate, &early, &last))
        CHECK(fmi3GetFloat64(c, vr_out, (size_t)count, before, (size_t)count))
        status = fmi3DoStep(c, 1e-3, 1e300, fmi3True, &event, &terminate, &early, &last);
        CHECK(fmi3GetFloat64(c, vr_out, (size_t)count, after, (size_t)count))
        printf("step 1e300: %d, state kept: %s\n", status, memcmp(before, after, sizeof(double) * count) ? "no" : "yes");
        CHECK(fmi3DoStep(c, 1e-3, 1e-3, fmi3True, &event, &terminate, &early, &last))
    }
    CHECK(fmi3Terminate(c))
    fmi3FreeInstance(c);
    if (is(mistake, "double-free")) {
        fmi3FreeInstance(c);
        printf("freed twice\n");
    }
    return 0;
}

/* x += h * RK4 increment of dx/dt = f(t, x), f evaluated by the FMU through set_x and get_dx. */
typedef int (*Derivatives)(void *c, double t, const double *x, double *dx, int n);

static int rk4(Derivatives f, void *c, double t, double h, double *x, int n)
{
    double k[4][MAX_STATES], y[MAX_STATES];
    static const double at[4] = {0.0, 0.5, 0.5, 1.0};
    int s, i;
    for (s = 0; s < 4; s++) {
        for (i = 0; i < n; i++) y[i] = s == 0 ? x[i] : x[i] + at[s] * h * k[s - 1][i];
        if (f(c, t + at[s] * h, y, k[s], n)) return 1;
    }
    for (i = 0; i < n; i++) x[i] += h / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
    return 0;
}

static fmi2SetTimeTYPE *set_time2;
static fmi2SetContinuousStatesTYPE *set_x2;
static fmi2GetDerivativesTYPE *get_dx2;

static int derivatives2(void *c, double t, const double *x, double *dx, int n)
{
    return set_time2(c, t) > 1 || set_x2(c, x, (size_t)n) > 1 || get_dx2(c, dx, (size_t)n) > 1;
}

/* An FMI 2.0 FMU in model exchange: initialise, leave event mode, integrate, free. */
static int run2me(void *lib, char **argv, FILE *in, const unsigned *vr_out, int count, int n)
{
    fmi2CallbackFunctions cb = {log2_message, calloc, free, NULL, NULL};
    fmi2Component c;
    fmi2EventInfo info;
    fmi2Boolean enter_event, terminate;
    double dt, u[2], y[MAX_OUTPUTS], x[MAX_STATES], t = 0.0;
    unsigned vr_in[2] = {0, 1};
    FIND(fmi2InstantiateTYPE, fmi2Instantiate) FIND(fmi2SetupExperimentTYPE, fmi2SetupExperiment)
    FIND(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode)
    FIND(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode) FIND(fmi2SetRealTYPE, fmi2SetReal)
    FIND(fmi2GetRealTYPE, fmi2GetReal) FIND(fmi2NewDiscreteStatesTYPE, fmi2NewDiscreteStates)
    FIND(fmi2EnterContinuousTimeModeTYPE, fmi2EnterContinuousTimeMode)
    FIND(fmi2GetContinuousStatesTYPE, fmi2GetContinuousStates)
    FIND(fmi2CompletedIntegratorStepTYPE, fmi2CompletedIntegratorStep) FIND(fmi2TerminateTYPE, fmi2Terminate)
    FIND(fmi2FreeInstanceTYPE, fmi2FreeInstance) FIND(fmi2SetTimeTYPE, fmi2SetTime)
    FIND(fmi2SetContinuousStatesTYPE, fmi2SetContinuousStates) FIND(fmi2GetDerivativesTYPE, fmi2GetDerivatives)
    set_time2 = fmi2SetTime; set_x2 = fmi2SetContinuousStates; get_dx2 = fmi2GetDerivatives;
    c = fmi2Instantiate("host", fmi2ModelExchange, argv[4], argv[3], &cb, fmi2False, fmi2False);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 4; }
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0))
    CHECK(fmi2EnterInitializationMode(c))
    CHECK(fmi2ExitInitializationMode(c))
    do { CHECK(fmi2NewDiscreteStates(c, &info)) } while (info.newDiscreteStatesNeeded);
    CHECK(fmi2EnterContinuousTimeMode(c))
    CHECK(fmi2GetContinuousStates(c, x, (size_t)n))
    CHECK(fmi2GetReal(c, vr_out, (size_t)count, y))
    print_row(y, count);
    while (fscanf(in, "%lf,%lf,%lf", &dt, &u[0], &u[1]) == 3) {
        CHECK(fmi2SetReal(c, vr_in, 2, u))
        if (rk4(derivatives2, c, t, dt, x, n)) { fprintf(stderr, "derivatives failed at t = %g\n", t); return 3; }
        t += dt;
        CHECK(fmi2SetTime(c, t))
        CHECK(fmi2SetContinuousStates(c, x, (size_t)n))
        CHECK(fmi2CompletedIntegratorStep(c, fmi2True, &enter_event, &terminate))
        CHECK(fmi2GetReal(c, vr_out, (size_t)count, y))
        print_row(y, count);
    }
    CHECK(fmi2Terminate(c))
    fmi2FreeInstance(c);
    return 0;
}

static fmi3SetTimeTYPE *set_time3;
static fmi3SetContinuousStatesTYPE *set_x3;
static fmi3GetContinuousStateDerivativesTYPE *get_dx3;

static int derivatives3(void *c, double t, const double *x, double *dx, int n)
{
    return set_time3(c, t) > 1 || set_x3(c, x, (size_t)n) > 1 || get_dx3(c, dx, (size_t)n) > 1;
}

/* An FMI 3.0 FMU in model exchange, as run2me. */
static int run3me(void *lib, char **argv, FILE *in, const unsigned *vr_out, int count, int n)
{
    fmi3Instance c;
    fmi3Boolean update, terminate, nominals, values, defined, enter_event;
    fmi3Float64 next;
    size_t states;
    double dt, u[2], y[MAX_OUTPUTS], x[MAX_STATES], t = 0.0;
    unsigned vr_in[2] = {0, 1};
    FIND(fmi3InstantiateModelExchangeTYPE, fmi3InstantiateModelExchange)
    FIND(fmi3EnterInitializationModeTYPE, fmi3EnterInitializationMode)
    FIND(fmi3ExitInitializationModeTYPE, fmi3ExitInitializationMode) FIND(fmi3SetFloat64TYPE, fmi3SetFloat64)
    FIND(fmi3GetFloat64TYPE, fmi3GetFloat64) FIND(fmi3UpdateDiscreteStatesTYPE, fmi3UpdateDiscreteStates)
    FIND(fmi3EnterContinuousTimeModeTYPE, fmi3EnterContinuousTimeMode)
    FIND(fmi3GetNumberOfContinuousStatesTYPE, fmi3GetNumberOfContinuousStates)
    FIND(fmi3GetContinuousStatesTYPE, fmi3GetContinuousStates)
    FIND(fmi3CompletedIntegratorStepTYPE, fmi3CompletedIntegratorStep) FIND(fmi3TerminateTYPE, fmi3Terminate)
    FIND(fmi3FreeInstanceTYPE, fmi3FreeInstance) FIND(fmi3SetTimeTYPE, fmi3SetTime)
    FIND(fmi3SetContinuousStatesTYPE, fmi3SetContinuousStates)
    FIND(fmi3GetContinuousStateDerivativesTYPE, fmi3GetContinuousStateDerivatives)
    set_time3 = fmi3SetTime; set_x3 = fmi3SetContinuousStates; get_dx3 = fmi3GetContinuousStateDerivatives;
    c = fmi3InstantiateModelExchange("host", argv[4], argv[3], fmi3False, fmi3False, NULL, log3_message);
    if (!c) { fprintf(stderr, "fmi3InstantiateModelExchange failed\n"); return 4; }
    CHECK(fmi3GetNumberOfContinuousStates(c, &states))
    if ((int)states != n) { fprintf(stderr, "the FMU has %d states, not %d\n", (int)states, n); return 3; }
    CHECK(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0))
    CHECK(fmi3ExitInitializationMode(c))
    do { CHECK(fmi3UpdateDiscreteStates(c, &update, &terminate, &nominals, &values, &defined, &next)) } while (update);
    CHECK(fmi3EnterContinuousTimeMode(c))
    CHECK(fmi3GetContinuousStates(c, x, (size_t)n))
    CHECK(fmi3GetFloat64(c, vr_out, (size_t)count, y, (size_t)count))
    print_row(y, count);
    while (fscanf(in, "%lf,%lf,%lf", &dt, &u[0], &u[1]) == 3) {
        CHECK(fmi3SetFloat64(c, vr_in, 2, u, 2))
        if (rk4(derivatives3, c, t, dt, x, n)) { fprintf(stderr, "derivatives failed at t = %g\n", t); return 3; }
        t += dt;
        CHECK(fmi3SetTime(c, t))
        CHECK(fmi3SetContinuousStates(c, x, (size_t)n))
        CHECK(fmi3CompletedIntegratorStep(c, fmi3True, &enter_event, &terminate))
        CHECK(fmi3GetFloat64(c, vr_out, (size_t)count, y, (size_t)count))
        print_row(y, count);
    }
    CHECK(fmi3Terminate(c))
    fmi3FreeInstance(c);
    return 0;
}

int main(int argc, char **argv)
{
    void *lib;
    FILE *in;
    unsigned vr_out[MAX_OUTPUTS];
    int version, first, count, cycles, k, i, status = 0, me, states = 0;
    double first_mb = 0.0;
    int mistake = argc == 9 && is(argv[7], "--mistake");
    if (argc != 8 && argc != 9) {
        fprintf(stderr, "usage: fmi_host [me]VERSION LIBRARY RESOURCES TOKEN FIRST_VR N (INPUT.csv [CYCLES | N_STATES] | --mistake NAME)\n");
        return 1;
    }
    me = strncmp(argv[1], "me", 2) == 0;
    version = atoi(argv[1] + (me ? 2 : 0));
    first = atoi(argv[5]);
    count = atoi(argv[6]);
    cycles = argc == 9 && !mistake && !me ? atoi(argv[8]) : 1;
    if (me) states = argc == 9 ? atoi(argv[8]) : 0;
    if (count < 1 || count > MAX_OUTPUTS || cycles < 1 || (version != 2 && version != 3) ||
        (me && (states < 1 || states > MAX_STATES)))
        return 1;
    for (i = 0; i < count; i++) vr_out[i] = (unsigned)(first + i);
    lib = LOAD(argv[2]);
    if (!lib) { fprintf(stderr, "cannot load %s\n", argv[2]); return 1; }
    if (mistake) return (version == 2 ? mistake2 : mistake3)(lib, argv, vr_out, count, argv[8]);
    in = fopen(argv[7], "r");
    if (!lib || !in) { fprintf(stderr, "cannot load %s or open %s\n", argv[2], argv[7]); return 1; }
    if (me) {
        status = (version == 2 ? run2me : run3me)(lib, argv, in, vr_out, count, states);
        fclose(in);
        return status;
    }
    for (k = 0; k < cycles && !status; k++) {
        rewind(in);
        status = (version == 2 ? run2 : run3)(lib, argv, in, vr_out, count, k == 0);
        if (k == 0) first_mb = resident_mb();
    }
    if (argc == 9 && !status) fprintf(stderr, "resident MB: %.3f %.3f\n", first_mb, resident_mb());
    fclose(in);
    return status;
}
