/*
 * wavecat FMI 2.0 bridge: instances, the state machine and the call frame.
 *
 * The FMU's binary (wavecat_fmi2_loader.c) finds a Python 3 runtime, loads it with global symbols
 * and then this library, which is compiled against that Python's headers. The bridge is what
 * pythonfmu's C++ wrapper (libpythonfmu-export.so) was to the FMU, rewritten so that the FMI 2.0
 * contract holds call by call, whatever the host does:
 *
 * - A state machine after FMI 2.0 section 4.2.4 (instantiated, initialization mode, step
 *   complete, step failed, terminated, error), one table (WC_CALLS, bridge.h) of the states each
 *   function is allowed in. Every function is a BEGIN ... END frame: BEGIN checks the handle, the
 *   state and re-entrancy; END is the only place where an outcome changes the state, and the
 *   only place where the host is called (its logger). An illegal call gets fmi2Error and one log
 *   line, and changes nothing.
 * - Arguments are checked before Python sees them (bridge_values.c, bridge_state.c).
 * - The slave never frees itself. A Python exception is caught, logged with the callback's name
 *   and becomes fmi2Error; the instance goes to the error state (get values, get/set FMU state,
 *   reset, free), never to a freed pointer.
 * - Statuses: a message the slave logs with status error during a call makes that call
 *   fmi2Error. A rejected argument changes nothing and the instance stays in its state. A failed
 *   computation (exitInitializationMode, doStep, get*) or an exception puts it in the error state.
 *   do_step returning False with no error logged is fmi2Discard (step failed).
 * - Instance handles are checked against the live instances: a handle freed before (a double
 *   fmi2FreeInstance, a call after it) or never returned is fmi2Error, never dereferenced.
 * - Re-entrant hosts: the host's logger may call the instance again while a call hands over its
 *   messages. Getters, status queries and fmi2SetDebugLogging are served; a call that would change
 *   the instance under the outer call is fmi2Error with one line; fmi2FreeInstance from the logger
 *   frees the instance when the outer call returns (the handle is dead at once). Calls nest at most
 *   MAX_DEPTH deep.
 * - Threads: different instances may be used from different threads at once (the live registry
 *   is locked, Python work holds the GIL); one instance is used by one thread at a time (FMI 2.0).
 */
#include "bridge.h"
#include "common/wavecat_util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const struct {
    const char *name;
    int states;
    int flags;
} CALLS[N_CALLS] = {
#define AS_ROW(name, states, flags) {#name, states, flags},
    WC_CALLS(AS_ROW)
#undef AS_ROW
};

const char *call_name(CallId id) { return CALLS[id].name; }

/* ---- the live instances: a handle the host freed (or never got) is never dereferenced ------------ */

static WcLive live = WC_LIVE_INIT;

static int add_live(Inst *c) { return wc_live_add(&live, c) ? 0 : -1; }

/* Remove `c` from the live set; returns whether it was there. */
static int remove_live(Inst *c) { return wc_live_remove(&live, c); }

static Inst *as_inst(fmi2Component comp) { return wc_live_has(&live, comp) ? (Inst *)comp : NULL; }

static void destroy(Inst *c) {
    if (Py_IsInitialized()) {
        PyGILState_STATE g = PyGILState_Ensure();
        free_states(c);
        clear_slave(c);
        for (int i = 0; i <= MAX_DEPTH; ++i) Py_CLEAR(c->strings[i]);
        Py_CLEAR(c->cls);
        PyGILState_Release(g);
    }
    clear_messages(&c->log);
    for (size_t i = 0; i < c->n_categories; ++i) free(c->categories[i]);
    free(c->categories);
    free(c->kinds);
    free(c->name);
    free(c->guid);
    free(c->resources);
    free(c->module);
    free(c->class_name);
    free(c);
}

/* ---- the call frame --------------------------------------------------------------------------------- */

static const char *state_name(int state) {
    switch (state) {
    case ST_INSTANTIATED: return "instantiated";
    case ST_INIT: return "initialization mode";
    case ST_STEP_COMPLETE: return "step complete";
    case ST_STEP_FAILED: return "step failed";
    case ST_TERMINATED: return "terminated";
    case ST_ERROR: return "error";
    default: return "unknown";
    }
}

/* Hand the messages of the call to the host (depth still counts this call), then end it. */
static void hand_over(Inst *c) {
    Messages batch = c->log;
    memset(&c->log, 0, sizeof c->log);
    flush_log(c, &batch);
    if (--c->depth == 0 && c->doomed) destroy(c);
}

fmi2Status call_end(Call *call) {
    Inst *c = call->c;
    if (call->status >= fmi2Error) {
        if (call->enter_error && c->state != ST_ERROR) {
            c->prev_state = c->state;
            c->state = ST_ERROR;
        }
    } else if (call->next_state) {
        c->state = call->next_state;
    }
    hand_over(c);
    return call->status;
}

Inst *call_begin(Call *call, fmi2Component comp, CallId id) {
    memset(call, 0, sizeof *call);
    call->id = id;
    call->status = fmi2Error;
    Inst *c = as_inst(comp);
    if (!c || c->depth >= MAX_DEPTH) return NULL; /* no instance to log for; or a logger that always calls again */
    call->c = c;
    const char *fn = CALLS[id].name;
    if (c->depth++ == 0) {
        c->active = id;
    } else if (!(CALLS[id].flags & REENTRANT)) {
        logf_(c, fmi2Error, "%s: %s was called from the host's logger during %s: only getters, status queries and "
              "fmi2SetDebugLogging may be called then (or fmi2FreeInstance)", c->name, fn, CALLS[c->active].name);
        call_end(call);
        return NULL;
    }
    if (!(c->state & CALLS[id].states)) {
        if (c->state == ST_ERROR)
            logf_(c, fmi2Error, "%s: %s is not allowed in the error state (after an earlier fmi2Error): call "
                  "fmi2Reset, fmi2SetFMUstate or fmi2FreeInstance", c->name, fn);
        else
            logf_(c, fmi2Error, "%s: %s is not allowed in state %s (FMI 2.0 Co-Simulation state machine)", c->name,
                  fn, state_name(c->state));
        call_end(call);
        return NULL;
    }
    if ((CALLS[id].flags & NEEDS_SLAVE) && !c->slave) {
        logf_(c, fmi2Error, "%s: %s: the instance has no slave (fmi2Reset failed to create it): call fmi2Reset "
              "again or fmi2FreeInstance", c->name, fn);
        call_end(call);
        return NULL;
    }
    call->status = fmi2OK;
    return c;
}

/* ---- instantiate and free ------------------------------------------------------------------------- */

static int import_work(Inst *c, void *error) { return import_class(c, (char *)error, 2048) == 0 ? 0 : -2; }

EXPORT fmi2Component wc_instantiate(const WcSetup *setup, char *error, size_t error_size) {
    Inst *c = (Inst *)calloc(1, sizeof(Inst));
    if (c) {
        c->name = strdup(setup->instance_name ? setup->instance_name : "");
        c->guid = strdup(setup->guid ? setup->guid : "");
        c->resources = strdup(setup->resources ? setup->resources : "");
        c->module = strdup(setup->module ? setup->module : "");
        c->class_name = strdup(setup->class_name ? setup->class_name : "");
    }
    if (!c || !c->name || !c->guid || !c->resources || !c->module || !c->class_name) {
        snprintf(error, error_size, "out of memory");
        if (c) destroy(c);
        return NULL;
    }
    if (setup->functions) c->cb = *setup->functions;
    c->process = setup->process;
    c->visible = setup->visible != 0;
    c->logging_on = setup->logging_on != 0;
    c->state = ST_INSTANTIATED;
    char why[2048] = "";
    if (py_run(c, "instantiate", import_work, why) != fmi2OK) {
        snprintf(error, error_size, "%s", why[0] ? why : "the slave cannot be created");
        destroy(c);
        return NULL;
    }
    if (add_live(c) != 0) {
        snprintf(error, error_size, "out of memory");
        destroy(c);
        return NULL;
    }
    c->depth = 1; /* the slave's messages of its creation: handed over as at the end of a call */
    c->active = ID_fmi2SetDebugLogging;
    int freed = 0;
    Messages batch = c->log;
    memset(&c->log, 0, sizeof c->log);
    flush_log(c, &batch);
    freed = c->doomed;
    if (--c->depth == 0 && freed) {
        destroy(c);
        snprintf(error, error_size, "the host's logger freed the instance while it was being created");
        return NULL;
    }
    return c;
}

EXPORT void wc_fmi2FreeInstance(fmi2Component comp) {
    Inst *c = (Inst *)comp;
    if (!c || !remove_live(c)) return; /* a handle freed twice, or not ours: nothing happens */
    if (c->depth > 0)
        c->doomed = 1; /* freed from the logger: the outer call frees it as it returns */
    else
        destroy(c);
}

/* ---- setup and modes --------------------------------------------------------------------------------- */

EXPORT fmi2Status wc_fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n,
                                         const fmi2String categories[]) {
    BEGIN(fmi2SetDebugLogging);
    if (n > 0 && !categories) REJECT("%s: fmi2SetDebugLogging with %zu categories and a NULL array", c->name, n);
    if (loggingOn != fmi2True && loggingOn != fmi2False)
        REJECT("%s: fmi2SetDebugLogging: loggingOn = %d is not fmi2True (1) or fmi2False (0)", c->name, loggingOn);
    char **copy = n > 0 ? (char **)calloc(n, sizeof(char *)) : NULL;
    int ok = n == 0 || copy != NULL;
    for (size_t i = 0; ok && i < n; ++i) ok = (copy[i] = strdup(categories[i] ? categories[i] : "")) != NULL;
    if (!ok) {
        for (size_t i = 0; copy && i < n; ++i) free(copy[i]);
        free(copy);
        REJECT("%s: fmi2SetDebugLogging: out of memory", c->name);
    }
    for (size_t i = 0; i < c->n_categories; ++i) free(c->categories[i]);
    free(c->categories);
    c->categories = copy;
    c->n_categories = n;
    c->logging_on = loggingOn;
    END;
}

typedef struct {
    double start, stop, tolerance;
    int stop_defined, tolerance_defined;
} Experiment;

static int setup_work(Inst *c, void *ctx) {
    Experiment *e = (Experiment *)ctx;
    PyObject *stop = e->stop_defined ? PyFloat_FromDouble(e->stop) : Py_NewRef(Py_None);
    PyObject *tol = e->tolerance_defined ? PyFloat_FromDouble(e->tolerance) : Py_NewRef(Py_None);
    PyObject *t0 = PyFloat_FromDouble(e->start);
    PyObject *r = (stop && tol && t0) ? PyObject_CallFunctionObjArgs(c->m[M_setup_experiment], t0, stop, tol, NULL)
                                      : NULL;
    Py_XDECREF(stop);
    Py_XDECREF(tol);
    Py_XDECREF(t0);
    Py_XDECREF(r);
    return r ? 0 : -1;
}

EXPORT fmi2Status wc_fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                         fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    BEGIN(fmi2SetupExperiment);
    const char *problem = NULL;
    if (toleranceDefined != fmi2True && toleranceDefined != fmi2False) problem = "toleranceDefined is not a Boolean";
    else if (stopTimeDefined != fmi2True && stopTimeDefined != fmi2False) problem = "stopTimeDefined is not a Boolean";
    else if (!isfinite(startTime)) problem = "startTime must be finite";
    else if (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime))
        problem = "stopTime must be finite and not before startTime";
    else if (toleranceDefined && !(isfinite(tolerance) && tolerance > 0.0)) problem = "tolerance must be in (0, inf)";
    if (problem)
        REJECT("%s: fmi2SetupExperiment(startTime = %.17g s, stopTime = %.17g s, tolerance = %.17g): %s", c->name,
               startTime, stopTime, tolerance, problem);
    Experiment e = {startTime, stopTime, tolerance, stopTimeDefined, toleranceDefined};
    call.enter_error = 1;
    CHECK(py_run(c, "setup_experiment", setup_work, &e));
    c->time_defined = 1;
    c->time = startTime;
    c->stop_defined = stopTimeDefined;
    c->stop = stopTime;
    END;
}

static int method_work(Inst *c, void *method) {
    PyObject *r = PyObject_CallNoArgs(c->m[*(MethodId *)method]);
    Py_XDECREF(r);
    return r ? 0 : -1;
}

static fmi2Status mode_call(Inst *c, Call *call, MethodId method, int next_state) {
    call->enter_error = 1;
    fmi2Status status = py_run(c, METHOD_NAMES[method], method_work, &method);
    if (status == fmi2OK) call->next_state = next_state;
    return status;
}

EXPORT fmi2Status wc_fmi2EnterInitializationMode(fmi2Component comp) {
    BEGIN(fmi2EnterInitializationMode);
    CHECK(mode_call(c, &call, M_enter_initialization_mode, ST_INIT));
    END;
}

EXPORT fmi2Status wc_fmi2ExitInitializationMode(fmi2Component comp) {
    BEGIN(fmi2ExitInitializationMode);
    CHECK(mode_call(c, &call, M_exit_initialization_mode, ST_STEP_COMPLETE));
    END;
}

EXPORT fmi2Status wc_fmi2Terminate(fmi2Component comp) {
    BEGIN(fmi2Terminate);
    CHECK(mode_call(c, &call, M_terminate, ST_TERMINATED));
    END;
}

/* A slave with HOOK_RESET resets itself (the packed FMU keeps its members loaded); any other gets a
   new slave object, as pythonfmu does. */
static int reset_work(Inst *c, void *ctx) {
    (void)ctx;
    if (c->slave && PyObject_HasAttrString(c->slave, HOOK_RESET)) {
        PyObject *r = PyObject_CallMethod(c->slave, HOOK_RESET, NULL);
        Py_XDECREF(r);
        return r ? 0 : -1;
    }
    return make_slave(c);
}

EXPORT fmi2Status wc_fmi2Reset(fmi2Component comp) {
    BEGIN(fmi2Reset);
    call.enter_error = 1;
    CHECK(py_run(c, "reset", reset_work, NULL));
    call.next_state = ST_INSTANTIATED;
    c->time_defined = c->stop_defined = c->terminated = 0;
    c->time = c->stop = 0.0;
    END;
}

/* ---- status queries and what this FMU does not provide ------------------------------------------ */

EXPORT fmi2Status wc_fmi2CancelStep(fmi2Component comp) {
    BEGIN(fmi2CancelStep); /* allowed in no state: fmi2DoStep never returns fmi2Pending */
    END;
}

EXPORT fmi2Status wc_fmi2GetStatus(fmi2Component comp, const fmi2StatusKind k, fmi2Status *v) {
    BEGIN(fmi2GetStatus);
    (void)v;
    logf_(c, fmi2Warning, "%s: fmi2GetStatus(kind %d): no status of this kind (fmi2DoStep never returns fmi2Pending)",
          c->name, (int)k);
    call.status = fmi2Discard;
    END;
}

EXPORT fmi2Status wc_fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind k, fmi2Real *v) {
    BEGIN(fmi2GetRealStatus);
    if (k == fmi2LastSuccessfulTime && v) {
        *v = c->time;
    } else {
        logf_(c, fmi2Warning, "%s: fmi2GetRealStatus(kind %d): only fmi2LastSuccessfulTime is available", c->name,
              (int)k);
        call.status = fmi2Discard;
    }
    END;
}

EXPORT fmi2Status wc_fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind k, fmi2Integer *v) {
    BEGIN(fmi2GetIntegerStatus);
    (void)v;
    logf_(c, fmi2Warning, "%s: fmi2GetIntegerStatus(kind %d): no Integer status is defined", c->name, (int)k);
    call.status = fmi2Discard;
    END;
}

EXPORT fmi2Status wc_fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind k, fmi2Boolean *v) {
    BEGIN(fmi2GetBooleanStatus);
    if (k == fmi2Terminated && v) {
        *v = c->terminated ? fmi2True : fmi2False;
    } else {
        logf_(c, fmi2Warning, "%s: fmi2GetBooleanStatus(kind %d): only fmi2Terminated is available", c->name, (int)k);
        call.status = fmi2Discard;
    }
    END;
}

EXPORT fmi2Status wc_fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind k, fmi2String *v) {
    BEGIN(fmi2GetStringStatus);
    (void)v;
    logf_(c, fmi2Warning, "%s: fmi2GetStringStatus(kind %d): no String status (nothing is pending)", c->name, (int)k);
    call.status = fmi2Discard;
    END;
}

EXPORT fmi2Status wc_fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vU[], size_t nU,
                                                  const fmi2ValueReference vK[], size_t nK, const fmi2Real dvK[],
                                                  fmi2Real dvU[]) {
    (void)vU, (void)nU, (void)vK, (void)nK, (void)dvK, (void)dvU;
    BEGIN(fmi2GetDirectionalDerivative);
    REJECT("%s: fmi2GetDirectionalDerivative is not supported: providesDirectionalDerivative is false", c->name);
    END;
}

EXPORT fmi2Status wc_fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                                 const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr, (void)n, (void)order, (void)value;
    BEGIN(fmi2SetRealInputDerivatives);
    REJECT("%s: fmi2SetRealInputDerivatives is not supported: canInterpolateInputs is false", c->name);
    END;
}

EXPORT fmi2Status wc_fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                                  const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)n, (void)order, (void)value;
    BEGIN(fmi2GetRealOutputDerivatives);
    REJECT("%s: fmi2GetRealOutputDerivatives is not supported: maxOutputDerivativeOrder is 0", c->name);
    END;
}
