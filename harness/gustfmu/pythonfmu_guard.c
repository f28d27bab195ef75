/*
 * The pythonfmu FMU's linux64 binary: a guard in front of pythonfmu 0.7.0's library.
 *
 * The build (gustfmu.pythonfmu_patch) ships pythonfmu's library, with its exit-time fix,
 * as binaries/linux64/libpythonfmu-export.so, and this guard, compiled with the FMU's GUID,
 * as binaries/linux64/<modelIdentifier>.so. The guard exports every FMI 2.0 function
 * pythonfmu's library exports and forwards each call to it, after refusing, with an error
 * message and NULL or fmi2Error, the host mistakes that pythonfmu's library crashes on:
 *
 *   fmi2Instantiate  a NULL instance name or callback structure (std::logic_error, abort);
 *                    a resource location that is NULL, empty, not a file: URI, or not a
 *                    folder holding the FMU's resources (abort or segfault); a GUID that is
 *                    not the model description's (accepted silently); model exchange;
 *   fmi2FreeInstance of an instance that is not live: freed already (double free);
 *   fmi2FreeFMUstate of a NULL state, ignored as FMI 2.0 says (segfault); the state
 *                    pointer is set to NULL once freed, as FMI 2.0 says (pythonfmu does not);
 *   any call with a NULL instance (segfault).
 *
 * Without Python's symbols in the process (a host started without LD_PRELOAD of libpython)
 * pythonfmu's library cannot be loaded: fmi2Instantiate then names the cause in a message
 * and returns NULL, where the stock binary fails to load or crashes silently.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fmi2Functions.h"
#include "fmi2_strings.h"
#include "live_instances.h"

#ifndef GUARD_GUID
#error "compile with -DGUARD_GUID='\"{the model description's guid}\"'"
#endif

#define INNER "libpythonfmu-export.so"
#define MESSAGE_SIZE 2048
#define PATH_SIZE 4096

/* Every function pythonfmu 0.7.0's library exports but fmi2GetTypesPlatform and fmi2GetVersion. */
#define FMI2_FUNCTIONS(X) \
    X(fmi2SetDebugLogging) X(fmi2Instantiate) X(fmi2FreeInstance) \
    X(fmi2SetupExperiment) X(fmi2EnterInitializationMode) X(fmi2ExitInitializationMode) X(fmi2Terminate) \
    X(fmi2Reset) X(fmi2GetReal) X(fmi2GetInteger) X(fmi2GetBoolean) X(fmi2GetString) X(fmi2SetReal) \
    X(fmi2SetInteger) X(fmi2SetBoolean) X(fmi2SetString) X(fmi2GetFMUstate) X(fmi2SetFMUstate) \
    X(fmi2FreeFMUstate) X(fmi2SerializedFMUstateSize) X(fmi2SerializeFMUstate) X(fmi2DeSerializeFMUstate) \
    X(fmi2GetDirectionalDerivative) X(fmi2SetRealInputDerivatives) X(fmi2GetRealOutputDerivatives) \
    X(fmi2DoStep) X(fmi2CancelStep) X(fmi2GetStatus) X(fmi2GetRealStatus) X(fmi2GetIntegerStatus) \
    X(fmi2GetBooleanStatus) X(fmi2GetStringStatus)

#define DECLARE(name) static name##TYPE *real_##name;
FMI2_FUNCTIONS(DECLARE)

static void *inner;
static char load_error[MESSAGE_SIZE];

__attribute__((constructor)) static void load_inner(void)
{   /* pythonfmu's library, from the folder of this one, by its path (never by its soname, which
       another pythonfmu FMU's library in the process has too) */
    Dl_info self;
    char path[PATH_SIZE];
    const char *slash;
    if (dladdr(load_error, &self) == 0 || self.dli_fname == NULL ||
        (slash = strrchr(self.dli_fname, '/')) == NULL) {
        snprintf(load_error, sizeof load_error, "the guard cannot find its own folder");
        return;
    }
    snprintf(path, sizeof path, "%.*s/%s", (int)(slash - self.dli_fname), self.dli_fname, INNER);
    inner = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (inner == NULL) {
        snprintf(load_error, sizeof load_error, "%s", dlerror());
        return;
    }
#define RESOLVE(name) \
    if ((*(void **)&real_##name = dlsym(inner, #name)) == NULL) { \
        snprintf(load_error, sizeof load_error, INNER " does not export %s", #name); \
        dlclose(inner); \
        inner = NULL; \
        return; \
    }
    FMI2_FUNCTIONS(RESOLVE)
}

__attribute__((destructor)) static void unload_inner(void)
{
    if (inner != NULL) dlclose(inner);
}

static void refuse(const fmi2CallbackFunctions *functions, fmi2String instanceName, const char *fmt, ...)
{   /* an error to the host's logger, formatted, with '%' doubled (the logger's message is itself a
       format string, and hosts that do not format it see the text) */
    char text[MESSAGE_SIZE], escaped[2 * MESSAGE_SIZE];
    va_list args;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    escape_percent(text, escaped, sizeof escaped);
    functions->logger(functions->componentEnvironment, instanceName ? instanceName : "", fmi2Error,
                      "logStatusError", escaped);
}

static const char *resource_folder(fmi2String location, char *out, size_t size)
{   /* the folder of a file: URI (fmi2_strings.h), if it holds the FMU's resources, or why not */
    struct stat st;
    char probe[PATH_SIZE + 32];
    const char *problem = file_uri_path(location, out, size);
    if (problem != NULL) return problem;
    if (strstr(out, "%20") != NULL) return "names a folder with \"%20\" in its name, which pythonfmu 0.7.0 misreads";
    snprintf(probe, sizeof probe, "%s/slavemodule.txt", out);
    if (stat(out, &st) != 0 || !S_ISDIR(st.st_mode)) return "is not a folder";
    if (stat(probe, &st) != 0 || !S_ISREG(st.st_mode)) return "is not the FMU's resources folder (no slavemodule.txt)";
    return NULL;
}

/* ------------------------------------------------------------ FMI functions */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    char folder[PATH_SIZE];
    const char *problem;
    fmi2Component c;
    if (functions == NULL || functions->logger == NULL || functions->allocateMemory == NULL ||
        functions->freeMemory == NULL)
        return NULL;
    if (inner == NULL) {
        refuse(functions, instanceName, "cannot load pythonfmu's library %s: %s (a host without Python needs "
               "LD_PRELOAD of libpython3.11 and a python3 with numpy and scipy on PATH)", INNER, load_error);
        return NULL;
    }
    if (instanceName == NULL) {
        refuse(functions, instanceName, "fmi2Instantiate: the instance name is NULL");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        refuse(functions, instanceName, "fmi2Instantiate: only co-simulation is supported");
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, GUARD_GUID) != 0) {
        refuse(functions, instanceName, "fmi2Instantiate: GUID %s does not match the model description's %s",
               fmuGUID ? fmuGUID : "(null)", GUARD_GUID);
        return NULL;
    }
    problem = resource_folder(fmuResourceLocation, folder, sizeof folder);
    if (problem != NULL) {
        refuse(functions, instanceName, "fmi2Instantiate: the resource location %s %s",
               fmuResourceLocation ? fmuResourceLocation : "(null)", problem);
        return NULL;
    }
    c = real_fmi2Instantiate(instanceName, fmuType, fmuGUID, folder, functions, visible, loggingOn);
    if (c != NULL && live_add(c) != 0) {
        real_fmi2FreeInstance(c);
        refuse(functions, instanceName, "fmi2Instantiate: out of memory");
        return NULL;
    }
    return c;
}

void fmi2FreeInstance(fmi2Component c)
{
    if (c != NULL && live_remove(c)) real_fmi2FreeInstance(c);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    fmi2Status status;
    if (c == NULL) return fmi2Error;
    if (state == NULL || *state == NULL) return fmi2OK;
    status = real_fmi2FreeFMUstate(c, state);
    if (status == fmi2OK) *state = NULL;
    return status;
}

/* The others are forwarded as they are; a NULL instance is an error. */
#define CALL(name, params, args) \
    fmi2Status name params { return c == NULL ? fmi2Error : real_##name args; }

CALL(fmi2SetDebugLogging, (fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]),
     (c, on, n, categories))
CALL(fmi2SetupExperiment, (fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real start,
                           fmi2Boolean stopDefined, fmi2Real stop), (c, tolDefined, tol, start, stopDefined, stop))
CALL(fmi2EnterInitializationMode, (fmi2Component c), (c))
CALL(fmi2ExitInitializationMode, (fmi2Component c), (c))
CALL(fmi2Terminate, (fmi2Component c), (c))
CALL(fmi2Reset, (fmi2Component c), (c))
CALL(fmi2GetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]), (c, vr, n, v))
CALL(fmi2GetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]), (c, vr, n, v))
CALL(fmi2GetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]), (c, vr, n, v))
CALL(fmi2GetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]), (c, vr, n, v))
CALL(fmi2SetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]), (c, vr, n, v))
CALL(fmi2SetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]),
     (c, vr, n, v))
CALL(fmi2SetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]),
     (c, vr, n, v))
CALL(fmi2SetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]),
     (c, vr, n, v))
CALL(fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate *state), (c, state))
CALL(fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate state), (c, state))
CALL(fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate state, size_t *size), (c, state, size))
CALL(fmi2SerializeFMUstate, (fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size),
     (c, state, bytes, size))
CALL(fmi2DeSerializeFMUstate, (fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state),
     (c, bytes, size, state))
CALL(fmi2GetDirectionalDerivative, (fmi2Component c, const fmi2ValueReference unknown[], size_t nUnknown,
                                    const fmi2ValueReference known[], size_t nKnown, const fmi2Real dvKnown[],
                                    fmi2Real dvUnknown[]), (c, unknown, nUnknown, known, nKnown, dvKnown, dvUnknown))
CALL(fmi2SetRealInputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                   const fmi2Integer order[], const fmi2Real v[]), (c, vr, n, order, v))
CALL(fmi2GetRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                    const fmi2Integer order[], fmi2Real v[]), (c, vr, n, order, v))
CALL(fmi2DoStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior), (c, t, h, noSetPrior))
CALL(fmi2CancelStep, (fmi2Component c), (c))
CALL(fmi2GetStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Status *v), (c, s, v))
CALL(fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Real *v), (c, s, v))
CALL(fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Integer *v), (c, s, v))
CALL(fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v), (c, s, v))
CALL(fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind s, fmi2String *v), (c, s, v))
