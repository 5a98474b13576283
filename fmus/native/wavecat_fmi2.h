/*
 * wavecat native FMI 2.0 layer: what the loader (wavecat_fmi2_loader.c, the FMU's binary) and the
 * engine (wavecat_fmi2_python.c, the Python side) share. FMI 2.0 types as the standard's headers
 * define them, the engine's function table and the setup the loader hands to the engine.
 */
#ifndef WAVECAT_FMI2_H
#define WAVECAT_FMI2_H

#include <stddef.h>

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

#define fmi2True 1
#define fmi2False 0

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

/* What the loader found, handed to the engine's wc_instantiate. */
typedef struct {
    const char *instance_name;
    const char *resources;     /* decoded path of the resources folder, no trailing slash */
    const char *module;        /* slave module (resources/<module>.py) */
    const char *class_name;    /* slave class */
    const char *python_home;   /* prefix of the runtime to initialize, NULL if the process has Python running */
    const char *python_path;   /* ':'-separated site folders to add when the engine initializes Python */
    const fmi2CallbackFunctions *functions;
    int visible;
    int logging_on;
} WcSetup;

/* The engine's functions after wc_instantiate: the FMI 2.0 Co-Simulation API, named wc_<name>. */
#define WC_FUNCTIONS(X)                                                                               \
    X(void, fmi2FreeInstance, (fmi2Component))                                                       \
    X(fmi2Status, fmi2SetDebugLogging, (fmi2Component, fmi2Boolean, size_t, const fmi2String[]))     \
    X(fmi2Status, fmi2SetupExperiment, (fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, \
                                        fmi2Real))                                                   \
    X(fmi2Status, fmi2EnterInitializationMode, (fmi2Component))                                      \
    X(fmi2Status, fmi2ExitInitializationMode, (fmi2Component))                                       \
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

/* Engine entry points besides the table. */
typedef fmi2Component (*wc_instantiate_fn)(const WcSetup *setup, char *error, size_t error_size);

#endif
