/*
 * wavecat native FMI 2.0 layer: what the loader (wavecat_fmi2_loader.c, the FMU's binary), the
 * bridge (bridge_*.c, the Python side) and the process object (wavecat_process.c) share. The FMI
 * types are the standard's own headers (fmi2/, unmodified).
 */
#ifndef WAVECAT_FMI2_H
#define WAVECAT_FMI2_H

#include <pthread.h>
#include <stddef.h>
#include <stdint.h>

#include "fmi2FunctionTypes.h"

/* The object every copy of the layer in a process shares (wavecat_process.c). */
#define WC_PROCESS_VERSION 1u
typedef struct {
    uint32_t version;
    pthread_mutex_t startup; /* held while a copy finds, loads and starts the Python runtime */
    pthread_mutex_t imports; /* recursive; held (without the GIL while waiting) while a slave module is imported */
} WcProcess;

/* What the loader found, handed to the bridge. */
typedef struct {
    const char *instance_name;
    const char *guid;          /* the FMU's GUID (serialized FMU states carry it) */
    const char *resources;     /* decoded path of the resources folder, no trailing slash */
    const char *module;        /* slave module (resources/<module>.py) */
    const char *class_name;    /* slave class */
    const char *python_home;   /* prefix of the runtime to initialize, NULL if the process has Python running */
    const char *python_path;   /* ':'-separated site folders to add when the bridge initializes Python */
    const fmi2CallbackFunctions *functions;
    WcProcess *process;        /* the process's shared object (wavecat_process.c) */
    int visible;
    int logging_on;
} WcSetup;

/* The bridge's FMI functions after wc_instantiate: the FMI 2.0 Co-Simulation API (the standard's
   function types), exported as wc_<name>. */
#define WC_FUNCTIONS(X)                                                                               \
    X(fmi2FreeInstance)                                                                               \
    X(fmi2SetDebugLogging)                                                                            \
    X(fmi2SetupExperiment)                                                                            \
    X(fmi2EnterInitializationMode)                                                                    \
    X(fmi2ExitInitializationMode)                                                                     \
    X(fmi2Terminate)                                                                                  \
    X(fmi2Reset)                                                                                      \
    X(fmi2GetReal)                                                                                    \
    X(fmi2GetInteger)                                                                                 \
    X(fmi2GetBoolean)                                                                                 \
    X(fmi2GetString)                                                                                  \
    X(fmi2SetReal)                                                                                    \
    X(fmi2SetInteger)                                                                                 \
    X(fmi2SetBoolean)                                                                                 \
    X(fmi2SetString)                                                                                  \
    X(fmi2GetFMUstate)                                                                                \
    X(fmi2SetFMUstate)                                                                                \
    X(fmi2FreeFMUstate)                                                                               \
    X(fmi2SerializedFMUstateSize)                                                                     \
    X(fmi2SerializeFMUstate)                                                                          \
    X(fmi2DeSerializeFMUstate)                                                                        \
    X(fmi2GetDirectionalDerivative)                                                                   \
    X(fmi2SetRealInputDerivatives)                                                                    \
    X(fmi2GetRealOutputDerivatives)                                                                   \
    X(fmi2DoStep)                                                                                     \
    X(fmi2CancelStep)                                                                                 \
    X(fmi2GetStatus)                                                                                  \
    X(fmi2GetRealStatus)                                                                              \
    X(fmi2GetIntegerStatus)                                                                           \
    X(fmi2GetBooleanStatus)                                                                           \
    X(fmi2GetStringStatus)

/* Engine entry points besides the table: start the runtime (the loader holds the process's
   start-up lock around it; 0 or -1 with the reason in `error`), then make an instance. */
typedef int (*wc_start_runtime_fn)(const WcSetup *setup, char *error, size_t error_size);
typedef fmi2Component (*wc_instantiate_fn)(const WcSetup *setup, char *error, size_t error_size);

#endif
