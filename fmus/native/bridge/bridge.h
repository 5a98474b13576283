/*
 * wavecat FMI 2.0 bridge: what its files share. The bridge is the FMI 2.0 Co-Simulation API over
 * a pythonfmu slave object (see bridge_calls.c for the contract it keeps). Its files, by job:
 *
 *   bridge_log.c       messages: collected during a call, handed to the host's logger at its end
 *   bridge_runtime.c   the Python runtime and the slave: start-up, the GIL, the slave protocol
 *   bridge_calls.c     instances, the state machine (one table) and the call frame (BEGIN/END)
 *   bridge_values.c    get/set of Real, Integer, Boolean, String; doStep
 *   bridge_state.c     FMU states: get, set, free, serialize
 */
#ifndef WAVECAT_BRIDGE_H
#define WAVECAT_BRIDGE_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <stdint.h>

#include "common/wavecat_fmi2.h"

#define EXPORT __attribute__((visibility("default")))

/* ---- the FMI 2.0 Co-Simulation states (section 4.2.4) ------------------------------------------ */
enum {
    ST_INSTANTIATED = 1,
    ST_INIT = 2,
    ST_STEP_COMPLETE = 4,
    ST_STEP_FAILED = 8,
    ST_TERMINATED = 16,
    ST_ERROR = 32,
};
#define ST_NONE 0
#define ST_ANY (ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR)
#define ST_GET (ST_INIT | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR)
#define ST_SET (ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE)
#define ST_STEPPED (ST_STEP_COMPLETE | ST_STEP_FAILED)

/* Flags of a call: it needs the slave object (absent only after a failed fmi2Reset); it may be
   made from the host's logger while another call on the instance hands over its messages (it
   changes nothing the outer call relies on). */
#define NEEDS_SLAVE 1
#define REENTRANT 2

/* The one table of the FMI functions: the states each is allowed in, and its flags. */
#define WC_CALLS(X)                                                                                   \
    X(fmi2SetDebugLogging, ST_ANY, REENTRANT)                                                         \
    X(fmi2SetupExperiment, ST_INSTANTIATED, NEEDS_SLAVE)                                              \
    X(fmi2EnterInitializationMode, ST_INSTANTIATED, NEEDS_SLAVE)                                      \
    X(fmi2ExitInitializationMode, ST_INIT, NEEDS_SLAVE)                                               \
    X(fmi2Terminate, ST_STEPPED, NEEDS_SLAVE)                                                         \
    X(fmi2Reset, ST_ANY, 0)                                                                           \
    X(fmi2GetReal, ST_GET, NEEDS_SLAVE | REENTRANT)                                                   \
    X(fmi2GetInteger, ST_GET, NEEDS_SLAVE | REENTRANT)                                                \
    X(fmi2GetBoolean, ST_GET, NEEDS_SLAVE | REENTRANT)                                                \
    X(fmi2GetString, ST_GET, NEEDS_SLAVE | REENTRANT)                                                 \
    X(fmi2SetReal, ST_SET, NEEDS_SLAVE)                                                               \
    X(fmi2SetInteger, ST_SET, NEEDS_SLAVE)                                                            \
    X(fmi2SetBoolean, ST_SET, NEEDS_SLAVE)                                                            \
    X(fmi2SetString, ST_SET, NEEDS_SLAVE)                                                             \
    X(fmi2GetFMUstate, ST_ANY, NEEDS_SLAVE)                                                           \
    X(fmi2SetFMUstate, ST_ANY, NEEDS_SLAVE)                                                           \
    X(fmi2FreeFMUstate, ST_ANY, NEEDS_SLAVE)                                                          \
    X(fmi2SerializedFMUstateSize, ST_ANY, NEEDS_SLAVE)                                                \
    X(fmi2SerializeFMUstate, ST_ANY, NEEDS_SLAVE)                                                     \
    X(fmi2DeSerializeFMUstate, ST_ANY, NEEDS_SLAVE)                                                   \
    X(fmi2GetDirectionalDerivative, ST_ANY, REENTRANT)                                                \
    X(fmi2SetRealInputDerivatives, ST_ANY, REENTRANT)                                                 \
    X(fmi2GetRealOutputDerivatives, ST_ANY, REENTRANT)                                                \
    X(fmi2DoStep, ST_STEP_COMPLETE, NEEDS_SLAVE)                                                      \
    X(fmi2CancelStep, ST_NONE, REENTRANT)                                                             \
    X(fmi2GetStatus, ST_STEPPED, REENTRANT)                                                           \
    X(fmi2GetRealStatus, ST_STEPPED, REENTRANT)                                                       \
    X(fmi2GetIntegerStatus, ST_STEPPED, REENTRANT)                                                    \
    X(fmi2GetBooleanStatus, ST_STEPPED, REENTRANT)                                                    \
    X(fmi2GetStringStatus, ST_STEPPED, REENTRANT)

#define AS_ID(name, states, flags) ID_##name,
typedef enum { WC_CALLS(AS_ID) N_CALLS } CallId;
#undef AS_ID

/* ---- the slave protocol: the Python methods the bridge calls, named once ----------------------- */
#define WC_SLAVE_METHODS(X)                                                                           \
    X(get_real) X(set_real) X(get_integer) X(set_integer) X(get_boolean) X(set_boolean) X(get_string) \
    X(set_string) X(do_step) X(setup_experiment) X(enter_initialization_mode) X(exit_initialization_mode) \
    X(terminate) X(_get_fmu_state) X(_set_fmu_state) X(_get_log_queue)
#define AS_METHOD(name) M_##name,
typedef enum { WC_SLAVE_METHODS(AS_METHOD) N_METHODS } MethodId;
#undef AS_METHOD
extern const char *const METHOD_NAMES[N_METHODS];
/* Class methods and optional hooks of the slave. */
#define STATE_TO_BYTES "_fmu_state_to_bytes"
#define STATE_FROM_BYTES "_fmu_state_from_bytes"
#define HOOK_RESET "_wavecat_reset"     /* fmi2Reset in place (else a new slave object is made) */
#define HOOK_RELEASE "_wavecat_release" /* free what the slave holds outside Python, before it is dropped */
#define MAX_STEP "max_step_size"         /* the longest communication step the slave takes [s], if it has a bound */

/* ---- messages ------------------------------------------------------------------------------------- */
typedef struct {
    fmi2Status status;
    char *category;
    char *text;
} Message;

typedef struct {
    Message *items;
    size_t n, cap;
    fmi2Status worst; /* the worst status among the messages of the current call */
} Messages;

/* ---- FMU states ------------------------------------------------------------------------------------ */
#define STATE_MAGIC 0x57435354u /* "WCST" */

typedef struct WcState {
    uint32_t magic;
    struct WcState *next;
    PyObject *py;    /* the slave's own state object */
    PyObject *bytes; /* its serialized bytes, kept from fmi2SerializedFMUstateSize to fmi2SerializeFMUstate */
    int fmi_state;
    int time_defined;
    double time;
    int stop_defined;
    double stop;
    int terminated;
} WcState;

/* ---- instances ------------------------------------------------------------------------------------ */
#define MAX_DEPTH 8 /* calls nested through the host's logger, the outermost included */

typedef struct {
    char *name;
    char *guid;
    char *resources;
    char *module;
    char *class_name;
    fmi2CallbackFunctions cb;
    WcProcess *process;
    int visible;
    int logging_on;
    size_t n_categories;
    char **categories;
    int state;
    int prev_state; /* the state before the error state (what a state taken in error restores) */
    int time_defined;
    double time;
    int stop_defined;
    double stop;
    int terminated;
    int time_warned; /* a communication point that was not the FMU's time was reported once */
    unsigned long long *kinds; /* the slave's variables, sorted: value reference << 8 | type letter (R, I, B, S) */
    size_t n_kinds;
    double max_step; /* the slave's MAX_STEP (inf if it has none): a longer step is refused before it runs */
    int depth;       /* calls in progress on this instance (> 1: made from the host's logger) */
    int doomed;      /* freed by the host during a call: destroyed when the outermost call ends */
    CallId active;   /* the outermost call in progress */
    Messages log;
    PyObject *cls;
    PyObject *slave;
    PyObject *queue;
    PyObject *m[N_METHODS];
    PyObject *strings[MAX_DEPTH + 1]; /* fmi2GetString's UTF-8 bytes per call depth, valid until the next one */
    WcState *states;
} Inst;

/* The frame of one FMI call (BEGIN ... END): the status it returns and what its end does to the
   instance's state. END is the only place where a call's outcome changes the state. */
typedef struct {
    Inst *c;
    CallId id;
    fmi2Status status;
    int next_state;  /* the state after success (0: unchanged) */
    int enter_error; /* a failure puts the instance in the error state (else it changes nothing) */
} Call;

Inst *call_begin(Call *call, fmi2Component comp, CallId id);
fmi2Status call_end(Call *call);
const char *call_name(CallId id);

#define BEGIN(fn)                                                                                     \
    Call call;                                                                                        \
    Inst *c = call_begin(&call, comp, ID_##fn);                                                       \
    if (!c) return call.status
#define END                                                                                           \
    goto end;                                                                                         \
    end:                                                                                              \
    return call_end(&call)
/* The call is refused (an illegal argument): fmi2Error, one log line, nothing changes. */
#define REJECT(...)                                                                                   \
    do {                                                                                              \
        logf_(c, fmi2Error, __VA_ARGS__);                                                             \
        call.status = fmi2Error;                                                                      \
        goto end;                                                                                     \
    } while (0)
/* The outcome of work done (a py_run status): a failure ends the call. */
#define CHECK(expr)                                                                                   \
    do {                                                                                              \
        fmi2Status s_ = (expr);                                                                       \
        if (s_ > call.status) call.status = s_;                                                       \
        if (s_ >= fmi2Error) goto end;                                                                \
    } while (0)

/* bridge_log.c */
void log_text(Inst *c, fmi2Status status, const char *category, const char *text);
__attribute__((format(printf, 3, 4))) void logf_(Inst *c, fmi2Status status, const char *fmt, ...);
void drain_queue(Inst *c);             /* the slave's queued messages into c->log; needs the GIL */
void log_exception(Inst *c, const char *where); /* the pending Python exception as one line; needs the GIL */
void flush_log(Inst *c, Messages *batch); /* hand a batch taken off c->log to the host's logger; no GIL */
void clear_messages(Messages *m);

/* bridge_runtime.c */
/* Work done with the GIL: returns 0, or -1 with a Python exception set, or -2 with the failure
   already logged. */
typedef int (*PyWork)(Inst *c, void *ctx);
fmi2Status py_run(Inst *c, const char *where, PyWork work, void *ctx);
int make_slave(Inst *c);  /* needs the GIL; -1 with an exception */
void clear_slave(Inst *c); /* needs the GIL */
int import_class(Inst *c, char *error, size_t error_size); /* needs the GIL */
PyObject *vr_list(const fmi2ValueReference vr[], size_t n);
/* The first value reference of vr[0..n) that is not a variable of type `kind` (R, I, B, S), or -1. */
long bad_reference(const Inst *c, const fmi2ValueReference vr[], size_t n, char kind);
void var_name(Inst *c, fmi2ValueReference vr, char *out, size_t size); /* needs the GIL */

/* bridge_state.c */
void free_states(Inst *c); /* needs the GIL */

#endif
