/* A minimal native FMI 2.0 host without Python, for the valgrind check of the native FMU.
 *
 * Usage: native_host UNZIPPED_FMU_DIR
 * Loads binaries/linux64/GustSectionNative.so, runs 1000 steps of a sine gust with a
 * state save/restore, a serialisation round trip, a discarded NaN step and a reset,
 * prints h at the end and exits 0 when every call behaved as specified.
 */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env; (void)name;
    va_start(args, message);
    fprintf(stderr, "[%d %s] ", (int)status, category);
    vfprintf(stderr, message, args);
    fprintf(stderr, "\n");
    va_end(args);
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }
#define CHECK(call, expected) if ((call) != (expected)) { fprintf(stderr, "line %d: %s did not return %s\n", __LINE__, #call, #expected); return 3; }

static char *read_guid(const char *dir)
{
    static char guid[256];
    char path[4096], line[8192];
    FILE *f;
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    f = fopen(path, "r");
    if (!f) return NULL;
    while (fgets(line, sizeof line, f)) {
        char *g = strstr(line, "guid=\"");
        if (g) { g += 6; *strchr(g, '"') = '\0'; strncpy(guid, g, sizeof guid - 1); fclose(f); return guid; }
    }
    fclose(f);
    return NULL;
}

int main(int argc, char **argv)
{
    char path[4096], uri[4200];
    void *lib;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c;
    fmi2ValueReference vr_w = 0, vr_h = 2, vr_bad = 123456; /* inputs w_G, beta_c; then h */
    fmi2Real w, h = 0.0, h_first = 0.0, h_again = 0.0;
    fmi2FMUstate state = NULL, restored = NULL;
    size_t size = 0;
    fmi2Byte *bytes;
    int k;
    const char *guid;
    if (argc != 2) return 1;
    snprintf(path, sizeof path, "%s/binaries/linux64/GustSectionNative.so", argv[1]);
    snprintf(uri, sizeof uri, "file://%s/resources", argv[1]);
    guid = read_guid(argv[1]);
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib || !guid) { fprintf(stderr, "cannot load %s\n", path); return 1; }
    {
        LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
        LOAD(fmi2ExitInitializationMode) LOAD(fmi2SetReal) LOAD(fmi2GetReal) LOAD(fmi2DoStep) LOAD(fmi2Terminate)
        LOAD(fmi2Reset) LOAD(fmi2GetFMUstate) LOAD(fmi2SetFMUstate) LOAD(fmi2FreeFMUstate)
        LOAD(fmi2SerializedFMUstateSize) LOAD(fmi2SerializeFMUstate) LOAD(fmi2DeSerializeFMUstate)
        c = fmi2Instantiate("host", fmi2CoSimulation, guid, uri, &cb, fmi2False, fmi2False);
        if (!c) return 4;
        CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK)
        CHECK(fmi2EnterInitializationMode(c), fmi2OK)
        CHECK(fmi2ExitInitializationMode(c), fmi2OK)
        for (k = 0; k < 1000; k++) {
            w = sin(20.0 * k * 1e-3);
            CHECK(fmi2SetReal(c, &vr_w, 1, &w), fmi2OK)
            CHECK(fmi2DoStep(c, k * 1e-3, 1e-3, fmi2True), fmi2OK)
            if (k == 499) CHECK(fmi2GetFMUstate(c, &state), fmi2OK)
        }
        CHECK(fmi2GetReal(c, &vr_h, 1, &h_first), fmi2OK)
        CHECK(fmi2SerializedFMUstateSize(c, state, &size), fmi2OK)
        bytes = malloc(size);
        CHECK(fmi2SerializeFMUstate(c, state, bytes, size), fmi2OK)
        CHECK(fmi2DeSerializeFMUstate(c, bytes, size, &restored), fmi2OK)
        free(bytes);
        CHECK(fmi2SetFMUstate(c, restored), fmi2OK)
        for (k = 500; k < 1000; k++) {
            w = sin(20.0 * k * 1e-3);
            fmi2SetReal(c, &vr_w, 1, &w);
            fmi2DoStep(c, k * 1e-3, 1e-3, fmi2True);
        }
        CHECK(fmi2GetReal(c, &vr_bad, 1, &h_again), fmi2Error) /* not a variable */
        CHECK(fmi2GetReal(c, &vr_h, 1, &h_again), fmi2OK)
        if (h_again != h_first) { fprintf(stderr, "restored run differs: %.17g %.17g\n", h_again, h_first); return 5; }
        w = NAN;
        CHECK(fmi2SetReal(c, &vr_w, 1, &w), fmi2OK)
        CHECK(fmi2DoStep(c, 1.0, 1e-3, fmi2True), fmi2Discard)
        CHECK(fmi2GetReal(c, &vr_h, 1, &h), fmi2OK)
        if (h != h_first) return 6;
        CHECK(fmi2FreeFMUstate(c, &state), fmi2OK)
        CHECK(fmi2FreeFMUstate(c, &restored), fmi2OK)
        CHECK(fmi2Terminate(c), fmi2OK)
        CHECK(fmi2Reset(c), fmi2OK)
        fmi2FreeInstance(c);
    }
    dlclose(lib);
    printf("%.17g\n", h_first);
    return 0;
}
