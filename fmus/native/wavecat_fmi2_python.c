/*
 * wavecat FMI 2.0 engine (linux64): the FMI 2.0 Co-Simulation API over a pythonfmu slave object.
 *
 * The FMU's binary (wavecat_fmi2_loader.c) finds a Python 3.11 runtime, loads it with global
 * symbols and then this library, which is compiled against that Python's headers. This file is
 * what pythonfmu's C++ wrapper (libpythonfmu-export.so) was to the FMU, rewritten so that the
 * FMI 2.0 contract holds call by call, whatever the host does:
 *
 * - A state machine after FMI 2.0 section 4.2.4 (instantiated, initialization mode, step
 *   complete, step failed, terminated, error). A call that is illegal in the current state gets
 *   fmi2Error and one log line, and changes nothing.
 * - Arguments are checked before Python sees them: NULL pointers, Booleans other than
 *   fmi2True/fmi2False, strings that are not UTF-8, doStep's communication point (finite) and
 *   step size (finite, > 0), and a defined stop time (a step past it is fmi2Error, as FMI 2.0
 *   requires). A communication point that is not the FMU's current time is fmi2Warning, logged
 *   once per instance: FMI 2.0 lets the master choose its points (Ecos, for one, hands decimated
 *   components the base step), so the FMU steps from its own state and takes the master's time.
 * - The slave never frees itself. A Python exception is caught, logged with the callback's name
 *   and becomes fmi2Error; the instance goes to the error state (get values, get/set FMU state,
 *   reset, free), never to a freed pointer.
 * - Statuses: a message the slave logs with status error during a call makes that call
 *   fmi2Error. A rejected argument (set* of a value the variable does not accept, an illegal
 *   call) changes nothing and the instance stays in its state. A failed computation
 *   (exitInitializationMode, doStep, get*) or an exception puts it in the error state.
 *   do_step returning False with no error logged is fmi2Discard (step failed).
 * - Instance handles are checked against the live instances: a handle freed before (a double
 *   fmi2FreeInstance, a call after it) or never returned is fmi2Error, never dereferenced.
 * - FMU states are owned by their instance: pointers are checked against the instance's list
 *   (an unknown pointer is fmi2Error, never dereferenced), fmi2GetFMUstate into an existing state
 *   overwrites it, fmi2FreeFMUstate sets the host's pointer to NULL, fmi2FreeInstance frees all.
 *   A state holds the FMI state and time with the slave's state; serialized bytes carry a header
 *   and are checked on deserialization.
 * - Python is initialized here only if the process has none running (a C host), isolated from
 *   the environment, without signal handlers and without writing bytecode, and it is never
 *   finalized: tearing an interpreter down from a library at process exit is what crashed C hosts
 *   with pythonfmu (Py_FinalizeEx on its worker thread). The process's exit reclaims it.
 * - Log messages are passed to the host's logger as a format string with every '%' doubled, so
 *   hosts that format and hosts that print see the same text.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wavecat_fmi2.h"

#define EXPORT __attribute__((visibility("default")))

enum {
    ST_INSTANTIATED = 1,
    ST_INIT = 2,
    ST_STEP_COMPLETE = 4,
    ST_STEP_FAILED = 8,
    ST_TERMINATED = 16,
    ST_ERROR = 32,
};
#define ST_ANY (ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR)
#define ST_GET (ST_INIT | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR)
#define ST_SET (ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE)

#define INSTANCE_MAGIC 0x57434154u /* "WCAT" */
#define STATE_MAGIC 0x57435354u    /* "WCST" */
#define SERIAL_MAGIC "WCFMUST1"

typedef struct WcState {
    uint32_t magic;
    struct WcState *next;
    PyObject *py; /* the slave's own state object */
    int fmi_state;
    int time_defined;
    double time;
    int stop_defined;
    double stop;
    int terminated;
} WcState;

typedef struct {
    uint32_t magic;
    char *name;
    char *resources;
    char *module;
    char *class_name;
    fmi2CallbackFunctions cb;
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
    int error_logged;
    int time_warned; /* a communication point that was not the FMU's time was reported once */
    PyObject *cls;
    PyObject *slave;
    PyObject *queue;
    PyObject *m_get_real;
    PyObject *m_set_real;
    PyObject *m_do_step;
    PyObject *strings; /* the UTF-8 bytes of the last fmi2GetString, valid until the next one */
    WcState *states;
} Inst;

/* ---- logging ------------------------------------------------------------------------------------ */

static const char *status_category(fmi2Status status) {
    switch (status) {
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    case fmi2Fatal: return "logStatusFatal";
    default: return "logAll";
    }
}

static int category_selected(const Inst *c, const char *category) {
    if (c->n_categories == 0) return 1;
    for (size_t i = 0; i < c->n_categories; ++i)
        if (category && strcmp(category, c->categories[i]) == 0) return 1;
    return 0;
}

/* Pass `text` to the host's logger as a format string: '%' doubled. */
static void emit(Inst *c, fmi2Status status, const char *category, const char *text) {
    if (status >= fmi2Error) c->error_logged = 1;
    if (!c->cb.logger) return;
    if (!(status >= fmi2Warning || (c->logging_on && category_selected(c, category)))) return;
    size_t n = 0;
    for (const char *p = text; *p; ++p) n += (*p == '%') ? 2 : 1;
    char *fmt = (char *)malloc(n + 1);
    if (!fmt) return;
    char *q = fmt;
    for (const char *p = text; *p; ++p) {
        *q++ = *p;
        if (*p == '%') *q++ = '%';
    }
    *q = '\0';
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category ? category : status_category(status), fmt);
    free(fmt);
}

__attribute__((format(printf, 3, 4))) static void logf_(Inst *c, fmi2Status status, const char *fmt, ...) {
    char text[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    emit(c, status, status_category(status), text);
}

/* Forward the messages the slave queued during a call; needs the GIL. */
static void drain_log(Inst *c) {
    if (!c->queue || !PyList_Check(c->queue)) return;
    Py_ssize_t n = PyList_GET_SIZE(c->queue);
    for (Py_ssize_t i = 0; i < n; ++i) {
        PyObject *msg = PyList_GET_ITEM(c->queue, i);
        PyObject *st = PyObject_GetAttrString(msg, "status");
        PyObject *cat = PyObject_GetAttrString(msg, "category");
        PyObject *txt = PyObject_GetAttrString(msg, "msg");
        long status = st ? PyLong_AsLong(st) : (long)fmi2Error;
        if (status < fmi2OK || status > fmi2Fatal) status = fmi2Error;
        if (PyErr_Occurred()) PyErr_Clear();
        const char *category = (cat && PyUnicode_Check(cat)) ? PyUnicode_AsUTF8(cat) : NULL;
        if (!category) PyErr_Clear();
        PyObject *s = txt ? PyObject_Str(txt) : NULL;
        const char *text = s ? PyUnicode_AsUTF8(s) : NULL;
        if (!text) {
            PyErr_Clear();
            text = "(a message that cannot be shown)";
        }
        emit(c, (fmi2Status)status, category, text);
        Py_XDECREF(s);
        Py_XDECREF(st);
        Py_XDECREF(cat);
        Py_XDECREF(txt);
    }
    if (n > 0 && PyList_SetSlice(c->queue, 0, n, NULL) != 0) PyErr_Clear();
}

/* Log the pending Python exception as one error line naming the callback; needs the GIL. */
static void log_exception(Inst *c, const char *where) {
    PyObject *type, *value, *tb;
    PyErr_Fetch(&type, &value, &tb);
    PyErr_NormalizeException(&type, &value, &tb);
    const char *tname = type ? ((PyTypeObject *)type)->tp_name : "error";
    PyObject *s = value ? PyObject_Str(value) : NULL;
    const char *text = s ? PyUnicode_AsUTF8(s) : NULL;
    if (!text) {
        PyErr_Clear();
        text = "";
    }
    drain_log(c);
    logf_(c, fmi2Error, "%s: %s failed: %s: %.1500s", c->name, where, tname, text);
    Py_XDECREF(s);
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(tb);
}

/* ---- the runtime ---------------------------------------------------------------------------------- */

static pthread_mutex_t runtime_lock = PTHREAD_MUTEX_INITIALIZER;

static int add_site_dirs(const char *python_path, char *error, size_t error_size) {
    if (!python_path || !*python_path) return 0;
    PyObject *site = PyImport_ImportModule("site");
    if (!site) {
        PyErr_Clear();
        snprintf(error, error_size, "cannot import the site module");
        return -1;
    }
    char *copy = strdup(python_path);
    for (char *save = NULL, *dir = strtok_r(copy, ":", &save); dir; dir = strtok_r(NULL, ":", &save)) {
        PyObject *r = PyObject_CallMethod(site, "addsitedir", "s", dir);
        if (!r) PyErr_Clear();
        Py_XDECREF(r);
    }
    free(copy);
    Py_DECREF(site);
    return 0;
}

/* Initialize Python once if the process has none running. */
static int ensure_runtime(const WcSetup *setup, char *error, size_t error_size) {
    int rc = 0;
    pthread_mutex_lock(&runtime_lock);
    if (!Py_IsInitialized()) {
        if (!setup->python_home) {
            snprintf(error, error_size, "Python is not running in this process and no runtime was given");
            rc = -1;
            goto done;
        }
        PyPreConfig preconfig; /* file names as UTF-8 whatever the host's locale (env -i: C) */
        PyPreConfig_InitIsolatedConfig(&preconfig);
        preconfig.utf8_mode = 1;
        PyStatus pre = Py_PreInitialize(&preconfig);
        if (PyStatus_Exception(pre)) {
            snprintf(error, error_size, "Python runtime at %.1000s does not start: %.500s", setup->python_home,
                     pre.err_msg ? pre.err_msg : "unknown error");
            rc = -1;
            goto done;
        }
        PyConfig config;
        PyConfig_InitIsolatedConfig(&config);
        config.write_bytecode = 0;
        config.install_signal_handlers = 0;
        config.site_import = 1;
        config.user_site_directory = 0;
        config.buffered_stdio = 0;
        /* This interpreter runs nothing but FMUs: Python warnings (numpy's RuntimeWarning, ...) stay
           off the host's stderr; the FMUs report every failure through the FMI logger. */
        PyStatus status = PyWideStringList_Append(&config.warnoptions, L"ignore");
        if (!PyStatus_Exception(status))
            status = PyConfig_SetBytesString(&config, &config.home, setup->python_home);
        if (!PyStatus_Exception(status)) status = Py_InitializeFromConfig(&config);
        PyConfig_Clear(&config);
        if (PyStatus_Exception(status)) {
            snprintf(error, error_size, "Python runtime at %.1000s does not start: %.500s", setup->python_home,
                     status.err_msg ? status.err_msg : "unknown error");
            rc = -1;
            goto done;
        }
        rc = add_site_dirs(setup->python_path, error, error_size);
        PyEval_SaveThread(); /* release the GIL; every call takes it with PyGILState_Ensure */
    }
done:
    pthread_mutex_unlock(&runtime_lock);
    return rc;
}

/* ---- instances ---------------------------------------------------------------------------------- */

/* The live instances: a handle the host freed (or never got) is never dereferenced. */
static pthread_mutex_t live_lock = PTHREAD_MUTEX_INITIALIZER;
static Inst **live;
static size_t n_live, cap_live;

static int add_live(Inst *c) {
    pthread_mutex_lock(&live_lock);
    if (n_live == cap_live) {
        size_t cap = cap_live ? 2 * cap_live : 16;
        Inst **grown = (Inst **)realloc(live, cap * sizeof *grown);
        if (!grown) {
            pthread_mutex_unlock(&live_lock);
            return -1;
        }
        live = grown;
        cap_live = cap;
    }
    live[n_live++] = c;
    pthread_mutex_unlock(&live_lock);
    return 0;
}

/* Remove `c` from the live set; returns whether it was there. */
static int remove_live(Inst *c) {
    int found = 0;
    pthread_mutex_lock(&live_lock);
    for (size_t i = 0; i < n_live; ++i)
        if (live[i] == c) {
            live[i] = live[--n_live];
            found = 1;
            break;
        }
    pthread_mutex_unlock(&live_lock);
    return found;
}

static Inst *as_inst(fmi2Component c) {
    Inst *found = NULL;
    pthread_mutex_lock(&live_lock);
    for (size_t i = 0; i < n_live; ++i)
        if (live[i] == (Inst *)c) {
            found = live[i];
            break;
        }
    pthread_mutex_unlock(&live_lock);
    return found;
}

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

/* Illegal call in this state: fmi2Error, one line, nothing changes. */
static int allowed(Inst *c, const char *fn, int mask) {
    if (c->state & mask) return 1;
    if (c->state == ST_ERROR)
        logf_(c, fmi2Error,
              "%s: %s is not allowed in the error state (after an earlier fmi2Error): call fmi2Reset, "
              "fmi2SetFMUstate or fmi2FreeInstance",
              c->name, fn);
    else
        logf_(c, fmi2Error, "%s: %s is not allowed in state %s (FMI 2.0 Co-Simulation state machine)", c->name, fn,
              state_name(c->state));
    c->error_logged = 0;
    return 0;
}

static void enter_error(Inst *c) {
    if (c->state != ST_ERROR) c->prev_state = c->state;
    c->state = ST_ERROR;
}

static void free_states(Inst *c) {
    WcState *s = c->states;
    while (s) {
        WcState *next = s->next;
        Py_XDECREF(s->py);
        s->magic = 0;
        free(s);
        s = next;
    }
    c->states = NULL;
}

/* A slave that owns resources outside Python (the packed FMU's members) frees them in
   `_wavecat_release`, called before the slave is dropped (fmi2FreeInstance, a reset that makes a
   new slave); needs the GIL. */
static void clear_slave(Inst *c) {
    if (c->slave && PyObject_HasAttrString(c->slave, "_wavecat_release")) {
        PyObject *r = PyObject_CallMethod(c->slave, "_wavecat_release", NULL);
        if (!r) log_exception(c, "_wavecat_release");
        Py_XDECREF(r);
        drain_log(c);
    }
    Py_CLEAR(c->m_get_real);
    Py_CLEAR(c->m_set_real);
    Py_CLEAR(c->m_do_step);
    Py_CLEAR(c->queue);
    Py_CLEAR(c->slave);
}

/* A new slave object of the class (instantiate and reset); needs the GIL. */
static int make_slave(Inst *c) {
    clear_slave(c);
    PyObject *args = PyTuple_New(0);
    PyObject *kwargs = Py_BuildValue("{s:s,s:s,s:O}", "instance_name", c->name, "resources", c->resources, "visible",
                                     c->visible ? Py_True : Py_False);
    if (!args || !kwargs) {
        Py_XDECREF(args);
        Py_XDECREF(kwargs);
        return -1;
    }
    c->slave = PyObject_Call(c->cls, args, kwargs);
    Py_DECREF(args);
    Py_DECREF(kwargs);
    if (!c->slave) return -1;
    c->queue = PyObject_CallMethod(c->slave, "_get_log_queue", NULL);
    c->m_get_real = PyObject_GetAttrString(c->slave, "get_real");
    c->m_set_real = PyObject_GetAttrString(c->slave, "set_real");
    c->m_do_step = PyObject_GetAttrString(c->slave, "do_step");
    if (!c->queue || !c->m_get_real || !c->m_set_real || !c->m_do_step) return -1;
    return 0;
}

static int insert_path(const char *dir) {
    PyObject *path = PySys_GetObject("path"); /* borrowed */
    PyObject *entry = PyUnicode_DecodeFSDefault(dir);
    if (!path || !entry) {
        Py_XDECREF(entry);
        return -1;
    }
    int present = PySequence_Contains(path, entry);
    int rc = present < 0 ? -1 : (present ? 0 : PyList_Insert(path, 0, entry));
    Py_DECREF(entry);
    return rc;
}

static char *dup_or_empty(const char *s) { return strdup(s ? s : ""); }

static void destroy(Inst *c) {
    if (!c) return;
    if (Py_IsInitialized()) {
        PyGILState_STATE g = PyGILState_Ensure();
        free_states(c);
        clear_slave(c);
        Py_CLEAR(c->strings);
        Py_CLEAR(c->cls);
        PyGILState_Release(g);
    }
    for (size_t i = 0; i < c->n_categories; ++i) free(c->categories[i]);
    free(c->categories);
    free(c->name);
    free(c->resources);
    free(c->module);
    free(c->class_name);
    c->magic = 0;
    free(c);
}

EXPORT fmi2Component wc_instantiate(const WcSetup *setup, char *error, size_t error_size) {
    if (ensure_runtime(setup, error, error_size) != 0) return NULL;
    Inst *c = (Inst *)calloc(1, sizeof(Inst));
    if (!c) {
        snprintf(error, error_size, "out of memory");
        return NULL;
    }
    c->magic = INSTANCE_MAGIC;
    c->name = dup_or_empty(setup->instance_name);
    c->resources = dup_or_empty(setup->resources);
    c->module = dup_or_empty(setup->module);
    c->class_name = dup_or_empty(setup->class_name);
    if (setup->functions) c->cb = *setup->functions;
    c->visible = setup->visible != 0;
    c->logging_on = setup->logging_on != 0;
    c->state = ST_INSTANTIATED;

    PyGILState_STATE g = PyGILState_Ensure();
    int ok = 0;
    const char *step = "adding the resources folder to sys.path";
    if (insert_path(c->resources) == 0) {
        step = "importing the slave module";
        PyObject *module = PyImport_ImportModule(c->module);
        if (module) {
            step = "finding the slave class";
            c->cls = PyObject_GetAttrString(module, c->class_name);
            Py_DECREF(module);
            if (c->cls) {
                step = "creating the slave";
                ok = make_slave(c) == 0;
            }
        }
    }
    if (!ok) {
        PyObject *type, *value, *tb;
        PyErr_Fetch(&type, &value, &tb);
        PyObject *s = value ? PyObject_Str(value) : NULL;
        const char *text = s ? PyUnicode_AsUTF8(s) : NULL;
        if (!text) PyErr_Clear();
        snprintf(error, error_size, "%s %s from %.1000s failed: %s: %.800s", step, c->module, c->resources,
                 type ? ((PyTypeObject *)type)->tp_name : "error", text ? text : "");
        Py_XDECREF(s);
        Py_XDECREF(type);
        Py_XDECREF(value);
        Py_XDECREF(tb);
    } else {
        drain_log(c);
    }
    PyGILState_Release(g);
    if (!ok) {
        destroy(c);
        return NULL;
    }
    c->error_logged = 0;
    if (add_live(c) != 0) {
        snprintf(error, error_size, "out of memory");
        destroy(c);
        return NULL;
    }
    return c;
}

EXPORT void wc_fmi2FreeInstance(fmi2Component comp) {
    Inst *c = (Inst *)comp;
    if (c && remove_live(c)) destroy(c); /* a handle freed twice, or not ours: nothing happens */
}

/* ---- calls into the slave ----------------------------------------------------------------------- */

#define BEGIN_ANY_SLAVE(fn, mask)                                                                  \
    Inst *c = as_inst(comp);                                                                       \
    if (!c) return fmi2Error;                                                                      \
    if (!allowed(c, fn, mask)) return fmi2Error;                                                   \
    c->error_logged = 0

/* Calls that use the slave object: it exists unless a fmi2Reset failed to create it again. */
#define BEGIN(fn, mask)                                                                            \
    BEGIN_ANY_SLAVE(fn, mask);                                                                     \
    if (!c->slave) {                                                                               \
        logf_(c, fmi2Error, "%s: %s: the instance has no slave (fmi2Reset failed to create it): call " \
              "fmi2Reset again or fmi2FreeInstance", c->name, fn);                                  \
        c->error_logged = 0;                                                                       \
        return fmi2Error;                                                                          \
    }

/* Status of a call that ran Python: `result` NULL means an exception (logged here). */
static fmi2Status finish(Inst *c, PyObject *result, const char *where, int failure_enters_error) {
    if (!result) {
        log_exception(c, where);
        enter_error(c);
        c->error_logged = 0;
        return fmi2Error;
    }
    drain_log(c);
    int err = c->error_logged;
    c->error_logged = 0;
    if (err) {
        if (failure_enters_error) enter_error(c);
        return fmi2Error;
    }
    return fmi2OK;
}

static PyObject *vr_list(const fmi2ValueReference vr[], size_t n) {
    PyObject *list = PyList_New((Py_ssize_t)n);
    if (!list) return NULL;
    for (size_t i = 0; i < n; ++i) {
        PyObject *v = PyLong_FromUnsignedLong(vr[i]);
        if (!v) {
            Py_DECREF(list);
            return NULL;
        }
        PyList_SET_ITEM(list, (Py_ssize_t)i, v);
    }
    return list;
}

/* The variable's name for a message ("valueReference N" if it has none); needs the GIL. */
static void var_name(Inst *c, fmi2ValueReference vr, char *out, size_t size) {
    snprintf(out, size, "valueReference %u", vr);
    PyObject *vars = PyObject_GetAttrString(c->slave, "vars");
    PyObject *key = PyLong_FromUnsignedLong(vr);
    PyObject *var = (vars && key) ? PyObject_GetItem(vars, key) : NULL;
    PyObject *name = var ? PyObject_GetAttrString(var, "name") : NULL;
    const char *s = (name && PyUnicode_Check(name)) ? PyUnicode_AsUTF8(name) : NULL;
    if (s) snprintf(out, size, "%s (valueReference %u)", s, vr);
    PyErr_Clear();
    Py_XDECREF(name);
    Py_XDECREF(var);
    Py_XDECREF(key);
    Py_XDECREF(vars);
}

static int check_arrays(Inst *c, const char *fn, const void *vr, size_t n, const void *values) {
    if (n > 0 && (!vr || !values)) {
        logf_(c, fmi2Error, "%s: %s with %zu values and a NULL %s array", c->name, fn, n,
              !vr ? "valueReference" : "value");
        c->error_logged = 0;
        return 0;
    }
    return 1;
}

/* ---- FMI 2.0: setup and modes ------------------------------------------------------------------- */

EXPORT fmi2Status wc_fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n,
                                         const fmi2String categories[]) {
    BEGIN_ANY_SLAVE("fmi2SetDebugLogging", ST_ANY);
    if (n > 0 && !categories) {
        logf_(c, fmi2Error, "%s: fmi2SetDebugLogging with %zu categories and a NULL array", c->name, n);
        c->error_logged = 0;
        return fmi2Error;
    }
    if (loggingOn != fmi2True && loggingOn != fmi2False) {
        logf_(c, fmi2Error, "%s: fmi2SetDebugLogging: loggingOn = %d is not fmi2True (1) or fmi2False (0)", c->name,
              loggingOn);
        c->error_logged = 0;
        return fmi2Error;
    }
    for (size_t i = 0; i < c->n_categories; ++i) free(c->categories[i]);
    free(c->categories);
    c->categories = NULL;
    c->n_categories = 0;
    c->logging_on = loggingOn;
    if (n > 0) {
        c->categories = (char **)calloc(n, sizeof(char *));
        if (!c->categories) return fmi2Error;
        for (size_t i = 0; i < n; ++i) c->categories[i] = strdup(categories[i] ? categories[i] : "");
        c->n_categories = n;
    }
    return fmi2OK;
}

EXPORT fmi2Status wc_fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                         fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    BEGIN("fmi2SetupExperiment", ST_INSTANTIATED);
    const char *problem = NULL;
    if (toleranceDefined != fmi2True && toleranceDefined != fmi2False) problem = "toleranceDefined is not a Boolean";
    else if (stopTimeDefined != fmi2True && stopTimeDefined != fmi2False) problem = "stopTimeDefined is not a Boolean";
    else if (!isfinite(startTime)) problem = "startTime must be finite";
    else if (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime))
        problem = "stopTime must be finite and not before startTime";
    else if (toleranceDefined && !(isfinite(tolerance) && tolerance > 0.0)) problem = "tolerance must be in (0, inf)";
    if (problem) {
        logf_(c, fmi2Error, "%s: fmi2SetupExperiment(startTime = %.17g s, stopTime = %.17g s, tolerance = %.17g): %s",
              c->name, startTime, stopTime, tolerance, problem);
        c->error_logged = 0;
        return fmi2Error;
    }
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *stop = stopTimeDefined ? PyFloat_FromDouble(stopTime) : (Py_INCREF(Py_None), Py_None);
    PyObject *tol = toleranceDefined ? PyFloat_FromDouble(tolerance) : (Py_INCREF(Py_None), Py_None);
    PyObject *r = PyObject_CallMethod(c->slave, "setup_experiment", "dOO", startTime, stop, tol);
    Py_XDECREF(stop);
    Py_XDECREF(tol);
    fmi2Status status = finish(c, r, "setup_experiment", 1);
    Py_XDECREF(r);
    PyGILState_Release(g);
    if (status == fmi2OK) {
        c->time_defined = 1;
        c->time = startTime;
        c->stop_defined = stopTimeDefined;
        c->stop = stopTime;
    }
    return status;
}

static fmi2Status simple_call(Inst *c, const char *method) {
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *r = PyObject_CallMethod(c->slave, method, NULL);
    fmi2Status status = finish(c, r, method, 1);
    Py_XDECREF(r);
    PyGILState_Release(g);
    return status;
}

EXPORT fmi2Status wc_fmi2EnterInitializationMode(fmi2Component comp) {
    BEGIN("fmi2EnterInitializationMode", ST_INSTANTIATED);
    fmi2Status status = simple_call(c, "enter_initialization_mode");
    if (status == fmi2OK) c->state = ST_INIT;
    return status;
}

EXPORT fmi2Status wc_fmi2ExitInitializationMode(fmi2Component comp) {
    BEGIN("fmi2ExitInitializationMode", ST_INIT);
    fmi2Status status = simple_call(c, "exit_initialization_mode");
    if (status == fmi2OK) c->state = ST_STEP_COMPLETE;
    return status;
}

EXPORT fmi2Status wc_fmi2Terminate(fmi2Component comp) {
    BEGIN("fmi2Terminate", ST_STEP_COMPLETE | ST_STEP_FAILED);
    fmi2Status status = simple_call(c, "terminate");
    if (status == fmi2OK) c->state = ST_TERMINATED;
    return status;
}

EXPORT fmi2Status wc_fmi2Reset(fmi2Component comp) {
    BEGIN_ANY_SLAVE("fmi2Reset", ST_ANY);
    PyGILState_STATE g = PyGILState_Ensure();
    /* A slave with `_wavecat_reset` resets itself (the packed FMU keeps its members loaded);
       any other gets a new slave object, as pythonfmu does. */
    int own = c->slave && PyObject_HasAttrString(c->slave, "_wavecat_reset");
    int rc;
    if (own) {
        PyObject *r = PyObject_CallMethod(c->slave, "_wavecat_reset", NULL);
        rc = r ? 0 : -1;
        Py_XDECREF(r);
        if (rc == 0 && c->queue) drain_log(c);
    } else {
        rc = make_slave(c);
    }
    fmi2Status status = fmi2OK;
    if (rc != 0) {
        log_exception(c, own ? "reset (_wavecat_reset)" : "reset (a new slave)");
        status = fmi2Error;
    }
    PyGILState_Release(g);
    c->error_logged = 0;
    if (status != fmi2OK) {
        enter_error(c);
        return status;
    }
    c->state = ST_INSTANTIATED;
    c->time_defined = c->stop_defined = c->terminated = 0;
    c->time = c->stop = 0.0;
    return fmi2OK;
}

/* ---- FMI 2.0: values ------------------------------------------------------------------------------ */

EXPORT fmi2Status wc_fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    BEGIN("fmi2GetReal", ST_GET);
    if (!check_arrays(c, "fmi2GetReal", vr, n, value)) return fmi2Error;
    if (n == 0) return fmi2OK;
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *list = vr_list(vr, n);
    PyObject *r = list ? PyObject_CallOneArg(c->m_get_real, list) : NULL;
    Py_XDECREF(list);
    fmi2Status status = finish(c, r, "get_real", 1);
    if (status == fmi2OK) {
        if (!PyList_Check(r) || (size_t)PyList_GET_SIZE(r) != n) {
            logf_(c, fmi2Error, "%s: get_real returned %zd values for %zu value references", c->name,
                  PyList_Check(r) ? PyList_GET_SIZE(r) : (Py_ssize_t)-1, n);
            status = fmi2Error;
        } else {
            for (size_t i = 0; i < n && status == fmi2OK; ++i) {
                double v = PyFloat_AsDouble(PyList_GET_ITEM(r, (Py_ssize_t)i));
                if (PyErr_Occurred()) {
                    log_exception(c, "get_real (value conversion)");
                    status = fmi2Error;
                } else if (!isfinite(v)) {
                    char name[256];
                    var_name(c, vr[i], name, sizeof name);
                    logf_(c, fmi2Error, "%s: %s = %g is not a finite number", c->name, name, v);
                    status = fmi2Error;
                } else {
                    value[i] = v;
                }
            }
        }
        if (status != fmi2OK) enter_error(c);
        c->error_logged = 0;
    }
    Py_XDECREF(r);
    PyGILState_Release(g);
    return status;
}

EXPORT fmi2Status wc_fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    BEGIN("fmi2SetReal", ST_SET);
    if (!check_arrays(c, "fmi2SetReal", vr, n, value)) return fmi2Error;
    if (n == 0) return fmi2OK;
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *vrs = vr_list(vr, n);
    PyObject *vals = PyList_New((Py_ssize_t)n);
    for (size_t i = 0; vals && i < n; ++i) PyList_SET_ITEM(vals, (Py_ssize_t)i, PyFloat_FromDouble(value[i]));
    PyObject *r = (vrs && vals) ? PyObject_CallFunctionObjArgs(c->m_set_real, vrs, vals, NULL) : NULL;
    Py_XDECREF(vrs);
    Py_XDECREF(vals);
    fmi2Status status = finish(c, r, "set_real", 0);
    Py_XDECREF(r);
    PyGILState_Release(g);
    return status;
}

/* Integer, Boolean, String: through the slave's get_<kind>/set_<kind> with lists. */
static fmi2Status get_values(Inst *c, const char *method, const fmi2ValueReference vr[], size_t n, PyObject **out) {
    PyObject *list = vr_list(vr, n);
    PyObject *r = list ? PyObject_CallMethod(c->slave, method, "O", list) : NULL;
    Py_XDECREF(list);
    fmi2Status status = finish(c, r, method, 1);
    if (status == fmi2OK && (!PyList_Check(r) || (size_t)PyList_GET_SIZE(r) != n)) {
        logf_(c, fmi2Error, "%s: %s returned no list of %zu values", c->name, method, n);
        c->error_logged = 0;
        enter_error(c);
        status = fmi2Error;
    }
    if (status != fmi2OK) {
        Py_XDECREF(r);
        r = NULL;
    }
    *out = r;
    return status;
}

static fmi2Status set_values(Inst *c, const char *method, const fmi2ValueReference vr[], size_t n, PyObject *vals) {
    PyObject *vrs = vr_list(vr, n);
    PyObject *r = (vrs && vals) ? PyObject_CallMethod(c->slave, method, "OO", vrs, vals) : NULL;
    Py_XDECREF(vrs);
    fmi2Status status = finish(c, r, method, 0);
    Py_XDECREF(r);
    return status;
}

EXPORT fmi2Status wc_fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    BEGIN("fmi2GetInteger", ST_GET);
    if (!check_arrays(c, "fmi2GetInteger", vr, n, value)) return fmi2Error;
    if (n == 0) return fmi2OK;
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *r;
    fmi2Status status = get_values(c, "get_integer", vr, n, &r);
    for (size_t i = 0; status == fmi2OK && i < n; ++i) {
        int overflow = 0;
        long long v = PyLong_AsLongLongAndOverflow(PyList_GET_ITEM(r, (Py_ssize_t)i), &overflow);
        if (PyErr_Occurred() || overflow || v < INT32_MIN || v > INT32_MAX) {
            PyErr_Clear();
            char name[256];
            var_name(c, vr[i], name, sizeof name);
            logf_(c, fmi2Error, "%s: %s holds a value outside the FMI Integer range [%d, %d]", c->name, name,
                  INT32_MIN, INT32_MAX);
            c->error_logged = 0;
            enter_error(c);
            status = fmi2Error;
        } else {
            value[i] = (fmi2Integer)v;
        }
    }
    Py_XDECREF(r);
    PyGILState_Release(g);
    return status;
}

EXPORT fmi2Status wc_fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    BEGIN("fmi2GetBoolean", ST_GET);
    if (!check_arrays(c, "fmi2GetBoolean", vr, n, value)) return fmi2Error;
    if (n == 0) return fmi2OK;
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *r;
    fmi2Status status = get_values(c, "get_boolean", vr, n, &r);
    for (size_t i = 0; status == fmi2OK && i < n; ++i) {
        int t = PyObject_IsTrue(PyList_GET_ITEM(r, (Py_ssize_t)i));
        if (t < 0) {
            log_exception(c, "get_boolean (value conversion)");
            enter_error(c);
            status = fmi2Error;
        } else {
            value[i] = t ? fmi2True : fmi2False;
        }
    }
    Py_XDECREF(r);
    PyGILState_Release(g);
    return status;
}

EXPORT fmi2Status wc_fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    BEGIN("fmi2GetString", ST_GET);
    if (!check_arrays(c, "fmi2GetString", vr, n, value)) return fmi2Error;
    if (n == 0) return fmi2OK;
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *r;
    fmi2Status status = get_values(c, "get_string", vr, n, &r);
    if (status == fmi2OK) {
        PyObject *encoded = PyList_New((Py_ssize_t)n);
        for (size_t i = 0; encoded && status == fmi2OK && i < n; ++i) {
            PyObject *item = PyList_GET_ITEM(r, (Py_ssize_t)i);
            PyObject *b = PyUnicode_Check(item) ? PyUnicode_AsUTF8String(item) : NULL;
            if (!b) {
                PyErr_Clear();
                char name[256];
                var_name(c, vr[i], name, sizeof name);
                logf_(c, fmi2Error, "%s: %s holds no text that can be encoded as UTF-8", c->name, name);
                c->error_logged = 0;
                enter_error(c);
                status = fmi2Error;
                break;
            }
            PyList_SET_ITEM(encoded, (Py_ssize_t)i, b);
            value[i] = PyBytes_AS_STRING(b);
        }
        if (status == fmi2OK) {
            Py_XSETREF(c->strings, encoded);
        } else {
            Py_XDECREF(encoded);
        }
    }
    Py_XDECREF(r);
    PyGILState_Release(g);
    return status;
}

EXPORT fmi2Status wc_fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                    const fmi2Integer value[]) {
    BEGIN("fmi2SetInteger", ST_SET);
    if (!check_arrays(c, "fmi2SetInteger", vr, n, value)) return fmi2Error;
    if (n == 0) return fmi2OK;
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *vals = PyList_New((Py_ssize_t)n);
    for (size_t i = 0; vals && i < n; ++i) PyList_SET_ITEM(vals, (Py_ssize_t)i, PyLong_FromLong(value[i]));
    fmi2Status status = set_values(c, "set_integer", vr, n, vals);
    Py_XDECREF(vals);
    PyGILState_Release(g);
    return status;
}

EXPORT fmi2Status wc_fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                    const fmi2Boolean value[]) {
    BEGIN("fmi2SetBoolean", ST_SET);
    if (!check_arrays(c, "fmi2SetBoolean", vr, n, value)) return fmi2Error;
    if (n == 0) return fmi2OK;
    PyGILState_STATE g = PyGILState_Ensure();
    fmi2Status status = fmi2OK;
    for (size_t i = 0; i < n; ++i) {
        if (value[i] != fmi2True && value[i] != fmi2False) {
            char name[256];
            var_name(c, vr[i], name, sizeof name);
            logf_(c, fmi2Error, "%s: fmi2SetBoolean: %s = %d is invalid: must be fmi2True (1) or fmi2False (0)",
                  c->name, name, value[i]);
            c->error_logged = 0;
            status = fmi2Error;
            break;
        }
    }
    if (status == fmi2OK) {
        PyObject *vals = PyList_New((Py_ssize_t)n);
        for (size_t i = 0; vals && i < n; ++i) PyList_SET_ITEM(vals, (Py_ssize_t)i, PyBool_FromLong(value[i]));
        status = set_values(c, "set_boolean", vr, n, vals);
        Py_XDECREF(vals);
    }
    PyGILState_Release(g);
    return status;
}

/* Offset of the first byte that breaks UTF-8 (RFC 3629: no overlongs, no surrogates, <= U+10FFFF), or -1. */
static long utf8_error(const unsigned char *s) {
    const unsigned char *p = s;
    while (*p) {
        unsigned char b = *p;
        int len;
        unsigned int cp;
        if (b < 0x80) {
            ++p;
            continue;
        } else if ((b & 0xE0) == 0xC0) {
            len = 2;
            cp = b & 0x1F;
        } else if ((b & 0xF0) == 0xE0) {
            len = 3;
            cp = b & 0x0F;
        } else if ((b & 0xF8) == 0xF0) {
            len = 4;
            cp = b & 0x07;
        } else {
            return (long)(p - s);
        }
        for (int k = 1; k < len; ++k) {
            if ((p[k] & 0xC0) != 0x80) return (long)(p - s);
            cp = (cp << 6) | (p[k] & 0x3F);
        }
        if ((len == 2 && cp < 0x80) || (len == 3 && cp < 0x800) || (len == 4 && cp < 0x10000) || cp > 0x10FFFF ||
            (cp >= 0xD800 && cp <= 0xDFFF))
            return (long)(p - s);
        p += len;
    }
    return -1;
}

EXPORT fmi2Status wc_fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                   const fmi2String value[]) {
    BEGIN("fmi2SetString", ST_SET);
    if (!check_arrays(c, "fmi2SetString", vr, n, value)) return fmi2Error;
    if (n == 0) return fmi2OK;
    PyGILState_STATE g = PyGILState_Ensure();
    fmi2Status status = fmi2OK;
    for (size_t i = 0; i < n; ++i) {
        long bad = value[i] ? utf8_error((const unsigned char *)value[i]) : -2;
        if (bad != -1) {
            char name[256];
            var_name(c, vr[i], name, sizeof name);
            if (bad == -2)
                logf_(c, fmi2Error, "%s: fmi2SetString: the value for %s is a NULL pointer", c->name, name);
            else
                logf_(c, fmi2Error, "%s: fmi2SetString: the value for %s is not UTF-8 (byte 0x%02x at offset %ld)",
                      c->name, name, ((const unsigned char *)value[i])[bad], bad);
            c->error_logged = 0;
            status = fmi2Error;
            break;
        }
    }
    if (status == fmi2OK) {
        PyObject *vals = PyList_New((Py_ssize_t)n);
        for (size_t i = 0; vals && i < n; ++i) PyList_SET_ITEM(vals, (Py_ssize_t)i, PyUnicode_FromString(value[i]));
        status = set_values(c, "set_string", vr, n, vals);
        Py_XDECREF(vals);
    }
    PyGILState_Release(g);
    return status;
}

/* ---- FMI 2.0: stepping ----------------------------------------------------------------------------- */

EXPORT fmi2Status wc_fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    BEGIN("fmi2DoStep", ST_STEP_COMPLETE);
    const char *problem = NULL;
    char detail[512] = "";
    fmi2Status mismatch = fmi2OK;
    if (noSetPrior != fmi2True && noSetPrior != fmi2False) {
        problem = "noSetFMUStatePriorToCurrentPoint is not fmi2True (1) or fmi2False (0)";
    } else if (!isfinite(t)) {
        problem = "currentCommunicationPoint must be a finite number";
    } else if (!(isfinite(h) && h > 0.0)) {
        problem = "communicationStepSize must be in (0, inf)";
    } else if (c->stop_defined && t + h > c->stop * (1.0 + 1e-12) + 1e-9 * h) {
        snprintf(detail, sizeof detail, " (stopTime = %.17g s)", c->stop);
        problem = "the step ends after the stop time given to fmi2SetupExperiment";
    } else if (c->time_defined) {
        /* The master is free to choose its communication points (the FMI project's reading:
           modelica/Reference-FMUs#461); a point that is not where the FMU stands is a warning. */
        double tol = 1e-9 * h + 64.0 * 2.220446049250313e-16 * fmax(fabs(t), fabs(c->time));
        if (fabs(t - c->time) > tol) {
            mismatch = fmi2Warning;
            if (!c->time_warned)
                logf_(c, fmi2Warning,
                      "%s: fmi2DoStep(currentCommunicationPoint = %.17g s) while the FMU is at t = %.17g s: the step "
                      "of %.17g s starts from the FMU's state at %.17g s (reported once per instance)",
                      c->name, t, c->time, h, c->time);
            c->time_warned = 1;
        }
    }
    if (problem) {
        logf_(c, fmi2Error, "%s: fmi2DoStep(currentCommunicationPoint = %.17g s, communicationStepSize = %.17g s): "
              "%s%s", c->name, t, h, problem, detail);
        c->error_logged = 0;
        return fmi2Error;
    }
    c->error_logged = 0;
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *tt = PyFloat_FromDouble(t), *hh = PyFloat_FromDouble(h);
    PyObject *r = (tt && hh) ? PyObject_CallFunctionObjArgs(c->m_do_step, tt, hh, NULL) : NULL;
    Py_XDECREF(tt);
    Py_XDECREF(hh);
    fmi2Status status = finish(c, r, "do_step", 1);
    int proceed = 1;
    if (status == fmi2OK) {
        proceed = PyObject_IsTrue(r);
        if (proceed < 0) {
            log_exception(c, "do_step (result)");
            enter_error(c);
            status = fmi2Error;
        }
    }
    Py_XDECREF(r);
    PyGILState_Release(g);
    if (status != fmi2OK) return status;
    if (!proceed) {
        c->state = ST_STEP_FAILED;
        c->terminated = 1;
        return fmi2Discard;
    }
    c->time = t + h;
    c->time_defined = 1;
    return mismatch;
}

EXPORT fmi2Status wc_fmi2CancelStep(fmi2Component comp) {
    BEGIN("fmi2CancelStep", 0);
    return fmi2Error;
}

EXPORT fmi2Status wc_fmi2GetStatus(fmi2Component comp, const fmi2StatusKind k, fmi2Status *v) {
    BEGIN("fmi2GetStatus", ST_STEP_COMPLETE | ST_STEP_FAILED);
    (void)v;
    logf_(c, fmi2Warning, "%s: fmi2GetStatus(kind %d): no status of this kind (fmi2DoStep never returns fmi2Pending)",
          c->name, (int)k);
    return fmi2Discard;
}

EXPORT fmi2Status wc_fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind k, fmi2Real *v) {
    BEGIN("fmi2GetRealStatus", ST_STEP_COMPLETE | ST_STEP_FAILED);
    if (k == fmi2LastSuccessfulTime && v) {
        *v = c->time;
        return fmi2OK;
    }
    logf_(c, fmi2Warning, "%s: fmi2GetRealStatus(kind %d): only fmi2LastSuccessfulTime is available", c->name, (int)k);
    return fmi2Discard;
}

EXPORT fmi2Status wc_fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind k, fmi2Integer *v) {
    BEGIN("fmi2GetIntegerStatus", ST_STEP_COMPLETE | ST_STEP_FAILED);
    (void)v;
    logf_(c, fmi2Warning, "%s: fmi2GetIntegerStatus(kind %d): no Integer status is defined", c->name, (int)k);
    return fmi2Discard;
}

EXPORT fmi2Status wc_fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind k, fmi2Boolean *v) {
    BEGIN("fmi2GetBooleanStatus", ST_STEP_COMPLETE | ST_STEP_FAILED);
    if (k == fmi2Terminated && v) {
        *v = c->terminated ? fmi2True : fmi2False;
        return fmi2OK;
    }
    logf_(c, fmi2Warning, "%s: fmi2GetBooleanStatus(kind %d): only fmi2Terminated is available", c->name, (int)k);
    return fmi2Discard;
}

EXPORT fmi2Status wc_fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind k, fmi2String *v) {
    BEGIN("fmi2GetStringStatus", ST_STEP_COMPLETE | ST_STEP_FAILED);
    (void)v;
    logf_(c, fmi2Warning, "%s: fmi2GetStringStatus(kind %d): no String status (nothing is pending)", c->name, (int)k);
    return fmi2Discard;
}

static fmi2Status unsupported(Inst *c, const char *fn, const char *why) {
    logf_(c, fmi2Error, "%s: %s is not supported: %s", c->name, fn, why);
    c->error_logged = 0;
    return fmi2Error;
}

EXPORT fmi2Status wc_fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vU[], size_t nU,
                                                  const fmi2ValueReference vK[], size_t nK, const fmi2Real dvK[],
                                                  fmi2Real dvU[]) {
    (void)vU, (void)nU, (void)vK, (void)nK, (void)dvK, (void)dvU;
    BEGIN("fmi2GetDirectionalDerivative", ST_ANY);
    return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false");
}

EXPORT fmi2Status wc_fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                                 const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr, (void)n, (void)order, (void)value;
    BEGIN("fmi2SetRealInputDerivatives", ST_ANY);
    return unsupported(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false");
}

EXPORT fmi2Status wc_fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                                  const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)n, (void)order, (void)value;
    BEGIN("fmi2GetRealOutputDerivatives", ST_ANY);
    return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

/* ---- FMI 2.0: FMU state ----------------------------------------------------------------------------- */

static WcState *find_state(Inst *c, fmi2FMUstate p) {
    for (WcState *s = c->states; s; s = s->next)
        if ((void *)s == p) return s;
    return NULL;
}

static int bad_state(Inst *c, const char *fn, fmi2FMUstate p) {
    logf_(c, fmi2Error, "%s: %s: %p is not an FMU state of this instance (taken by fmi2GetFMUstate or "
          "fmi2DeSerializeFMUstate on it and not freed)", c->name, fn, p);
    c->error_logged = 0;
    return 0;
}

static void record_fmi(const Inst *c, WcState *s) {
    s->fmi_state = c->state == ST_ERROR ? c->prev_state : c->state;
    s->time_defined = c->time_defined;
    s->time = c->time;
    s->stop_defined = c->stop_defined;
    s->stop = c->stop;
    s->terminated = c->terminated;
}

EXPORT fmi2Status wc_fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    BEGIN("fmi2GetFMUstate", ST_ANY);
    if (!state) {
        logf_(c, fmi2Error, "%s: fmi2GetFMUstate with a NULL FMUstate pointer", c->name);
        c->error_logged = 0;
        return fmi2Error;
    }
    WcState *s = NULL;
    if (*state) {
        s = find_state(c, *state);
        if (!s) return bad_state(c, "fmi2GetFMUstate (into an existing state)", *state), fmi2Error;
    }
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *py = PyObject_CallMethod(c->slave, "_get_fmu_state", NULL);
    fmi2Status status = finish(c, py, "_get_fmu_state", 0);
    if (status == fmi2OK) {
        if (!s) {
            s = (WcState *)calloc(1, sizeof(WcState));
            if (!s) {
                Py_DECREF(py);
                PyGILState_Release(g);
                return fmi2Error;
            }
            s->magic = STATE_MAGIC;
            s->next = c->states;
            c->states = s;
        }
        Py_XSETREF(s->py, py);
        record_fmi(c, s);
        *state = s;
    } else {
        Py_XDECREF(py);
    }
    PyGILState_Release(g);
    return status;
}

static fmi2Status restore(Inst *c, WcState *s) {
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *r = PyObject_CallMethod(c->slave, "_set_fmu_state", "O", s->py);
    fmi2Status status = finish(c, r, "_set_fmu_state", 1);
    Py_XDECREF(r);
    PyGILState_Release(g);
    if (status == fmi2OK) {
        c->state = s->fmi_state;
        c->time_defined = s->time_defined;
        c->time = s->time;
        c->stop_defined = s->stop_defined;
        c->stop = s->stop;
        c->terminated = s->terminated;
    }
    return status;
}

EXPORT fmi2Status wc_fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    BEGIN("fmi2SetFMUstate", ST_ANY);
    WcState *s = find_state(c, state);
    if (!s) return bad_state(c, "fmi2SetFMUstate", state), fmi2Error;
    return restore(c, s);
}

EXPORT fmi2Status wc_fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    BEGIN("fmi2FreeFMUstate", ST_ANY);
    if (!state || !*state) return fmi2OK; /* nothing to free */
    WcState **link = &c->states;
    while (*link && (void *)*link != *state) link = &(*link)->next;
    if (!*link) return bad_state(c, "fmi2FreeFMUstate", *state), fmi2Error;
    WcState *s = *link;
    *link = s->next;
    PyGILState_STATE g = PyGILState_Ensure();
    Py_XDECREF(s->py);
    PyGILState_Release(g);
    s->magic = 0;
    free(s);
    *state = NULL;
    return fmi2OK;
}

#define HEADER_SIZE (8 + 4 * 4 + 3 * 8 + 8)

static PyObject *state_bytes(Inst *c, WcState *s) {
    return PyObject_CallMethod(c->cls, "_fmu_state_to_bytes", "O", s->py);
}

EXPORT fmi2Status wc_fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    BEGIN("fmi2SerializedFMUstateSize", ST_ANY);
    WcState *s = find_state(c, state);
    if (!s) return bad_state(c, "fmi2SerializedFMUstateSize", state), fmi2Error;
    if (!size) return unsupported(c, "fmi2SerializedFMUstateSize", "size is a NULL pointer");
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *b = state_bytes(c, s);
    fmi2Status status = finish(c, b, "_fmu_state_to_bytes", 0);
    if (status == fmi2OK && !PyBytes_Check(b)) {
        logf_(c, fmi2Error, "%s: _fmu_state_to_bytes returned no bytes", c->name);
        c->error_logged = 0;
        status = fmi2Error;
    }
    if (status == fmi2OK) *size = HEADER_SIZE + (size_t)PyBytes_GET_SIZE(b);
    Py_XDECREF(b);
    PyGILState_Release(g);
    return status;
}

static unsigned char *put(unsigned char *p, const void *v, size_t n) {
    memcpy(p, v, n);
    return p + n;
}

EXPORT fmi2Status wc_fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    BEGIN("fmi2SerializeFMUstate", ST_ANY);
    WcState *s = find_state(c, state);
    if (!s) return bad_state(c, "fmi2SerializeFMUstate", state), fmi2Error;
    if (!bytes) return unsupported(c, "fmi2SerializeFMUstate", "the byte array is a NULL pointer");
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *b = state_bytes(c, s);
    fmi2Status status = finish(c, b, "_fmu_state_to_bytes", 0);
    if (status == fmi2OK) {
        uint64_t n = PyBytes_Check(b) ? (uint64_t)PyBytes_GET_SIZE(b) : 0;
        if (!PyBytes_Check(b) || size != HEADER_SIZE + n) {
            logf_(c, fmi2Error, "%s: fmi2SerializeFMUstate: size %zu is not the %zu bytes that "
                  "fmi2SerializedFMUstateSize gives", c->name, size, (size_t)(HEADER_SIZE + n));
            c->error_logged = 0;
            status = fmi2Error;
        } else {
            int32_t ints[4] = {s->fmi_state, s->time_defined, s->stop_defined, s->terminated};
            double reals[3] = {s->time, s->stop, 0.0};
            unsigned char *p = (unsigned char *)bytes;
            p = put(p, SERIAL_MAGIC, 8);
            p = put(p, ints, sizeof ints);
            p = put(p, reals, sizeof reals);
            p = put(p, &n, 8);
            memcpy(p, PyBytes_AS_STRING(b), n);
        }
    }
    Py_XDECREF(b);
    PyGILState_Release(g);
    return status;
}

EXPORT fmi2Status wc_fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size,
                                             fmi2FMUstate *state) {
    BEGIN("fmi2DeSerializeFMUstate", ST_ANY);
    if (!state || (!bytes && size > 0))
        return unsupported(c, "fmi2DeSerializeFMUstate", "a NULL pointer for the bytes or the state");
    int32_t ints[4];
    double reals[3];
    uint64_t n = 0;
    const unsigned char *p = (const unsigned char *)bytes;
    int ok = size >= HEADER_SIZE && memcmp(p, SERIAL_MAGIC, 8) == 0;
    if (ok) {
        memcpy(ints, p + 8, sizeof ints);
        memcpy(reals, p + 8 + sizeof ints, sizeof reals);
        memcpy(&n, p + 8 + sizeof ints + sizeof reals, 8);
        int st = ints[0];
        ok = n == size - HEADER_SIZE &&
             (st == ST_INSTANTIATED || st == ST_INIT || st == ST_STEP_COMPLETE || st == ST_STEP_FAILED ||
              st == ST_TERMINATED) &&
             isfinite(reals[0]) && isfinite(reals[1]);
    }
    if (!ok) {
        logf_(c, fmi2Error, "%s: fmi2DeSerializeFMUstate: %zu bytes that are not a serialized state of this FMU",
              c->name, size);
        c->error_logged = 0;
        return fmi2Error;
    }
    PyGILState_STATE g = PyGILState_Ensure();
    PyObject *raw = PyBytes_FromStringAndSize((const char *)p + HEADER_SIZE, (Py_ssize_t)n);
    PyObject *py = raw ? PyObject_CallMethod(c->cls, "_fmu_state_from_bytes", "O", raw) : NULL;
    Py_XDECREF(raw);
    fmi2Status status = finish(c, py, "_fmu_state_from_bytes", 0);
    if (status == fmi2OK) {
        WcState *s = (WcState *)calloc(1, sizeof(WcState));
        if (!s) {
            Py_DECREF(py);
            PyGILState_Release(g);
            return fmi2Error;
        }
        s->magic = STATE_MAGIC;
        s->py = py;
        s->fmi_state = ints[0];
        s->time_defined = ints[1] != 0;
        s->stop_defined = ints[2] != 0;
        s->terminated = ints[3] != 0;
        s->time = reals[0];
        s->stop = reals[1];
        s->next = c->states;
        c->states = s;
        *state = s;
    } else {
        Py_XDECREF(py);
    }
    PyGILState_Release(g);
    return status;
}
