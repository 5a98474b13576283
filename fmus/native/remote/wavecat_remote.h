/*
 * wavecat native FMI 2.0 layer: out-of-process execution, the host's side (wavecat_remote.c). The
 * loader hands an instance to a worker process (wavecat_worker.c) when the host's Python cannot
 * serve the FMU, or when WAVECAT_PROCESS=out asks for it; the remote_* functions have the FMI
 * functions' signatures and forward them.
 */
#ifndef WAVECAT_REMOTE_H
#define WAVECAT_REMOTE_H

#include <stddef.h>

#include "fmi2FunctionTypes.h"

/* An instance in a worker that runs `loader` (this FMU's binary): NULL, with the reason in
   `error`, if the worker cannot be started or the instance not made there. `why` (why the
   instance runs out of process) is logged as a warning before the instance's own messages. */
fmi2Component remote_instantiate(const char *loader, const char *worker, fmi2String name, fmi2String guid,
                                 fmi2String uri, const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                 fmi2Boolean logging, const char *why, char *error, size_t error_size);

/* Whether `c` is a live instance of remote_instantiate (else: the bridge's, or none). */
int remote_owns(fmi2Component c);

#define REMOTE_FUNCTIONS(X)                                                                           \
    X(fmi2FreeInstance) X(fmi2SetDebugLogging) X(fmi2SetupExperiment) X(fmi2EnterInitializationMode) \
    X(fmi2ExitInitializationMode) X(fmi2Terminate) X(fmi2Reset) X(fmi2GetReal) X(fmi2GetInteger)      \
    X(fmi2GetBoolean) X(fmi2GetString) X(fmi2SetReal) X(fmi2SetInteger) X(fmi2SetBoolean)             \
    X(fmi2SetString) X(fmi2GetFMUstate) X(fmi2SetFMUstate) X(fmi2FreeFMUstate)                        \
    X(fmi2SerializedFMUstateSize) X(fmi2SerializeFMUstate) X(fmi2DeSerializeFMUstate)                 \
    X(fmi2GetDirectionalDerivative) X(fmi2SetRealInputDerivatives) X(fmi2GetRealOutputDerivatives)    \
    X(fmi2DoStep) X(fmi2CancelStep) X(fmi2GetStatus) X(fmi2GetRealStatus) X(fmi2GetIntegerStatus)     \
    X(fmi2GetBooleanStatus) X(fmi2GetStringStatus)
#define DECLARE_REMOTE(name) name##TYPE remote_##name;
REMOTE_FUNCTIONS(DECLARE_REMOTE)
#undef DECLARE_REMOTE

#endif
