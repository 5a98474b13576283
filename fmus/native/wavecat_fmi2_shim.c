/*
 * wavecat FMI 2.0 status shim (linux64).
 *
 * Why: pythonfmu's native wrapper has no path from Python code to fmi2Error. A Python exception
 * becomes fmi2Fatal and the instance is released; do_step returning False becomes fmi2Discard.
 * The FMI standard asks for fmi2Error when the FMU rejects a value: the simulation cannot go on
 * with the instance, but the host may reset it or restore a saved state, and the host must not
 * crash.
 *
 * What: this library is the FMU's binary (binaries/linux64/<modelIdentifier>.so). It loads
 * pythonfmu's binary (libpythonfmu-export.so, next to it) with RTLD_LOCAL and forwards every
 * fmi2 function to it. It wraps the logger callback of each instance. When the Python slave logs
 * a message with status fmi2Error during a call, the call returns fmi2Error, unless the inner
 * status was already fmi2Error or fmi2Fatal. The slaves' rule, then: validate, log one message
 * with Fmi2Status.error naming the variable, its value and the valid range, and return without
 * raising.
 *
 * Logging: the inner instance always logs. The shim forwards messages of status fmi2Warning
 * and above always, and lower ones only when the host enabled logging (fmi2Instantiate's
 * loggingOn or fmi2SetDebugLogging), for the categories the host selected.
 *
 * Exit-time double free in pythonfmu 0.7.0 (Linux). Its library keeps a global
 * std::shared_ptr<PyState> (instances hold no copy: createInstance assigns it to a by-value
 * argument). The library is never unloaded: its STB_GNU_UNIQUE symbols make it NODELETE. At
 * process exit the C++ static destructor releases the global, freeing PyState. Then the
 * library's __attribute__((destructor)) calls finalizePythonInterpreter(), which assigns nullptr
 * to the destroyed shared_ptr and releases the freed block again. The heap is corrupted
 * ("corrupted double-linked list", exit code 134); how often depends on the heap layout,
 * with or without this shim. The fix: right after loading the library, the shim registers an
 * atexit handler that calls finalizePythonInterpreter() itself. atexit handlers run in reverse
 * order, so it runs before the static destructor, while the shared_ptr is alive: PyState is
 * released once, as pythonfmu intends, and both later releases find an empty pointer. The shim
 * is linked with -z nodelete, so the handler's code stays mapped until exit.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FMI2_EXPORT __attribute__((visibility("default")))

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;

typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);

typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

/* ---- the inner (pythonfmu) library -------------------------------------------------------- */

#define INNER_FUNCTIONS(X)                                                                           \
    X(const char *, fmi2GetTypesPlatform, (void))                                                    \
    X(const char *, fmi2GetVersion, (void))                                                          \
    X(fmi2Status, fmi2SetDebugLogging, (fmi2Component, fmi2Boolean, size_t, const fmi2String[]))     \
    X(fmi2Component, fmi2Instantiate,                                                                \
      (fmi2String, fmi2Type, fmi2String, fmi2String, const fmi2CallbackFunctions *, fmi2Boolean,     \
       fmi2Boolean))                                                                                 \
    X(void, fmi2FreeInstance, (fmi2Component))                                                       \
    X(fmi2Status, fmi2SetupExperiment, (fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, \
                                        fmi2Real))                                                   \
    X(fmi2Status, fmi2EnterInitializationMode, (fmi2Component))                                      \
    X(fmi2Status, fmi2ExitInitializationMode, (fmi2Component))                                      \
    X(fmi2Status, fmi2Terminate, (fmi2Component))                                                    \
    X(fmi2Status, fmi2Reset, (fmi2Component))                                                        \
    X(fmi2Status, fmi2GetReal, (fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]))      \
    X(fmi2Status, fmi2GetInteger, (fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[])) \
    X(fmi2Status, fmi2GetBoolean, (fmi2Component, const fmi2ValueReference[], size_t, fmi2Boolean[])) \
    X(fmi2Status, fmi2GetString, (fmi2Component, const fmi2ValueReference[], size_t, fmi2String[]))  \
    X(fmi2Status, fmi2SetReal, (fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[])) \
    X(fmi2Status, fmi2SetInteger,                                                                    \
      (fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[]))                      \
    X(fmi2Status, fmi2SetBoolean,                                                                    \
      (fmi2Component, const fmi2ValueReference[], size_t, const fmi2Boolean[]))                      \
    X(fmi2Status, fmi2SetString,                                                                     \
      (fmi2Component, const fmi2ValueReference[], size_t, const fmi2String[]))                       \
    X(fmi2Status, fmi2GetFMUstate, (fmi2Component, fmi2FMUstate *))                                  \
    X(fmi2Status, fmi2SetFMUstate, (fmi2Component, fmi2FMUstate))                                    \
    X(fmi2Status, fmi2FreeFMUstate, (fmi2Component, fmi2FMUstate *))                                 \
    X(fmi2Status, fmi2SerializedFMUstateSize, (fmi2Component, fmi2FMUstate, size_t *))               \
    X(fmi2Status, fmi2SerializeFMUstate, (fmi2Component, fmi2FMUstate, fmi2Byte[], size_t))          \
    X(fmi2Status, fmi2DeSerializeFMUstate, (fmi2Component, const fmi2Byte[], size_t, fmi2FMUstate *)) \
    X(fmi2Status, fmi2GetDirectionalDerivative,                                                      \
      (fmi2Component, const fmi2ValueReference[], size_t, const fmi2ValueReference[], size_t,        \
       const fmi2Real[], fmi2Real[]))                                                                \
    X(fmi2Status, fmi2SetRealInputDerivatives,                                                       \
      (fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[], const fmi2Real[]))    \
    X(fmi2Status, fmi2GetRealOutputDerivatives,                                                      \
      (fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[], fmi2Real[]))          \
    X(fmi2Status, fmi2DoStep, (fmi2Component, fmi2Real, fmi2Real, fmi2Boolean))                      \
    X(fmi2Status, fmi2CancelStep, (fmi2Component))                                                   \
    X(fmi2Status, fmi2GetStatus, (fmi2Component, const fmi2StatusKind, fmi2Status *))                \
    X(fmi2Status, fmi2GetRealStatus, (fmi2Component, const fmi2StatusKind, fmi2Real *))              \
    X(fmi2Status, fmi2GetIntegerStatus, (fmi2Component, const fmi2StatusKind, fmi2Integer *))        \
    X(fmi2Status, fmi2GetBooleanStatus, (fmi2Component, const fmi2StatusKind, fmi2Boolean *))        \
    X(fmi2Status, fmi2GetStringStatus, (fmi2Component, const fmi2StatusKind, fmi2String *))

#define DECLARE_POINTER(ret, name, args) static ret(*inner_##name) args;
INNER_FUNCTIONS(DECLARE_POINTER)

static void *inner_lib;
static char load_error[2048];
static void (*inner_finalize)(void); /* pythonfmu's finalizePythonInterpreter, if exported */

static void release_python_state_at_exit(void) {
    if (inner_finalize) inner_finalize();
}

__attribute__((constructor)) static void load_inner(void) {
    Dl_info info;
    char path[4096];
    if (!dladdr((void *)&load_inner, &info) || !info.dli_fname) {
        snprintf(load_error, sizeof load_error, "wavecat shim: cannot locate its own binary");
        return;
    }
    snprintf(path, sizeof path, "%s", info.dli_fname);
    char *slash = strrchr(path, '/');
    size_t dir_len = slash ? (size_t)(slash - path + 1) : 0;
    snprintf(path + dir_len, sizeof path - dir_len, "libpythonfmu-export.so");
    inner_lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!inner_lib) {
        snprintf(load_error, sizeof load_error, "wavecat shim: cannot load %.700s: %.300s", path, dlerror());
        return;
    }
#define RESOLVE(ret, name, args)                                                                    \
    inner_##name = (ret(*) args)dlsym(inner_lib, #name);                                            \
    if (!inner_##name) {                                                                            \
        snprintf(load_error, sizeof load_error, "wavecat shim: %.900s lacks %s", path, #name);           \
        dlclose(inner_lib);                                                                         \
        inner_lib = NULL;                                                                           \
        return;                                                                                     \
    }
    INNER_FUNCTIONS(RESOLVE)
    inner_finalize = (void (*)(void))dlsym(inner_lib, "finalizePythonInterpreter");
    if (inner_finalize) atexit(release_python_state_at_exit);
}

/* ---- instances ---------------------------------------------------------------------------------- */

typedef struct {
    fmi2Component inner;
    fmi2CallbackFunctions user;   /* the host's callbacks */
    fmi2CallbackFunctions wrapped; /* what the inner instance gets */
    int error_logged;             /* an fmi2Error message was logged during the current call */
    int logging_on;
    size_t n_categories;
    char **categories;
} Shim;

static void clear_categories(Shim *s) {
    for (size_t i = 0; i < s->n_categories; ++i) free(s->categories[i]);
    free(s->categories);
    s->categories = NULL;
    s->n_categories = 0;
}

static int category_selected(const Shim *s, fmi2String category) {
    if (s->n_categories == 0) return 1;
    for (size_t i = 0; i < s->n_categories; ++i)
        if (category && strcmp(category, s->categories[i]) == 0) return 1;
    return 0;
}

static void shim_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                        fmi2String message, ...) {
    /* pythonfmu passes the finished text as the message (no format arguments): forward it as is,
       so hosts that format and hosts that do not (fmpy) show the same text. */
    Shim *s = (Shim *)env;
    if (status == fmi2Error) s->error_logged = 1;
    if (!s->user.logger) return;
    if (status >= fmi2Warning || (s->logging_on && category_selected(s, category)))
        s->user.logger(s->user.componentEnvironment, name, status, category, message ? message : "");
}

static fmi2Status with_error(Shim *s, fmi2Status status) {
    if (s->error_logged && status < fmi2Error) status = fmi2Error;
    s->error_logged = 0;
    return status;
}

#define SHIM(c) ((Shim *)(c))
#define FORWARD(c, call)                                                                             \
    do {                                                                                             \
        Shim *s_ = SHIM(c);                                                                          \
        if (!s_) return fmi2Error;                                                                   \
        s_->error_logged = 0;                                                                        \
        return with_error(s_, call);                                                                 \
    } while (0)

FMI2_EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
FMI2_EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String guid,
                                          fmi2String resourceLocation, const fmi2CallbackFunctions *functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn) {
    if (!inner_lib) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Fatal, "logStatusFatal", "%s",
                              load_error);
        return NULL;
    }
    Shim *s = (Shim *)calloc(1, sizeof(Shim));
    if (!s) return NULL;
    if (functions) s->user = *functions;
    s->wrapped = s->user;
    s->wrapped.logger = shim_logger;
    s->wrapped.componentEnvironment = s;
    s->wrapped.stepFinished = NULL;
    s->logging_on = loggingOn;
    s->inner = inner_fmi2Instantiate(instanceName, fmuType, guid, resourceLocation, &s->wrapped, visible, 1);
    s->error_logged = 0;
    if (!s->inner) {
        free(s);
        return NULL;
    }
    return s;
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c) {
    Shim *s = SHIM(c);
    if (!s) return;
    inner_fmi2FreeInstance(s->inner);
    clear_categories(s);
    free(s);
}

FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n,
                                           const fmi2String categories[]) {
    Shim *s = SHIM(c);
    if (!s) return fmi2Error;
    s->logging_on = loggingOn;
    clear_categories(s);
    if (n > 0 && categories) {
        s->categories = (char **)calloc(n, sizeof(char *));
        if (!s->categories) return fmi2Error;
        for (size_t i = 0; i < n; ++i) s->categories[i] = strdup(categories[i] ? categories[i] : "");
        s->n_categories = n;
    }
    return fmi2OK; /* the inner instance keeps logging everything; the shim filters */
}

FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                           fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    FORWARD(c, inner_fmi2SetupExperiment(s_->inner, toleranceDefined, tolerance, startTime, stopTimeDefined,
                                         stopTime));
}
FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    FORWARD(c, inner_fmi2EnterInitializationMode(s_->inner));
}
FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    FORWARD(c, inner_fmi2ExitInitializationMode(s_->inner));
}
FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component c) { FORWARD(c, inner_fmi2Terminate(s_->inner)); }
FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c) { FORWARD(c, inner_fmi2Reset(s_->inner)); }

#define GETSET(name, T)                                                                              \
    FMI2_EXPORT fmi2Status fmi2Get##name(fmi2Component c, const fmi2ValueReference vr[], size_t n, T v[]) { \
        FORWARD(c, inner_fmi2Get##name(s_->inner, vr, n, v));                                        \
    }                                                                                                \
    FMI2_EXPORT fmi2Status fmi2Set##name(fmi2Component c, const fmi2ValueReference vr[], size_t n,    \
                                         const T v[]) {                                              \
        FORWARD(c, inner_fmi2Set##name(s_->inner, vr, n, v));                                        \
    }
GETSET(Real, fmi2Real)
GETSET(Integer, fmi2Integer)
GETSET(Boolean, fmi2Boolean)
GETSET(String, fmi2String)

FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    FORWARD(c, inner_fmi2GetFMUstate(s_->inner, state));
}
FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    FORWARD(c, inner_fmi2SetFMUstate(s_->inner, state));
}
FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    FORWARD(c, inner_fmi2FreeFMUstate(s_->inner, state));
}
FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    FORWARD(c, inner_fmi2SerializedFMUstateSize(s_->inner, state, size));
}
FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    FORWARD(c, inner_fmi2SerializeFMUstate(s_->inner, state, bytes, size));
}
FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                               fmi2FMUstate *state) {
    FORWARD(c, inner_fmi2DeSerializeFMUstate(s_->inner, bytes, size, state));
}
FMI2_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vU[], size_t nU,
                                                    const fmi2ValueReference vK[], size_t nK, const fmi2Real dvK[],
                                                    fmi2Real dvU[]) {
    FORWARD(c, inner_fmi2GetDirectionalDerivative(s_->inner, vU, nU, vK, nK, dvK, dvU));
}
FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                                   const fmi2Integer order[], const fmi2Real value[]) {
    FORWARD(c, inner_fmi2SetRealInputDerivatives(s_->inner, vr, n, order, value));
}
FMI2_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                                    const fmi2Integer order[], fmi2Real value[]) {
    FORWARD(c, inner_fmi2GetRealOutputDerivatives(s_->inner, vr, n, order, value));
}
FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    FORWARD(c, inner_fmi2DoStep(s_->inner, t, h, noSetPrior));
}
FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { FORWARD(c, inner_fmi2CancelStep(s_->inner)); }

#define STATUS(name, T)                                                                              \
    FMI2_EXPORT fmi2Status fmi2Get##name##Status(fmi2Component c, const fmi2StatusKind k, T *v) {     \
        FORWARD(c, inner_fmi2Get##name##Status(s_->inner, k, v));                                    \
    }
FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) {
    FORWARD(c, inner_fmi2GetStatus(s_->inner, k, v));
}
STATUS(Real, fmi2Real)
STATUS(Integer, fmi2Integer)
STATUS(Boolean, fmi2Boolean)
STATUS(String, fmi2String)
