/*
 * wavecat FMI 2.0 bridge: the Python runtime and the slave.
 *
 * - Python is started here only if the process has none running (a C host), under the process's
 *   start-up lock that the loader holds (shared by every copy of this layer in the process:
 *   wavecat_process.c), isolated from the environment, without signal handlers and without writing
 *   bytecode, and it is never finalized: tearing an interpreter down from a library at process exit
 *   is what crashed C hosts with pythonfmu (Py_FinalizeEx on its worker thread). The process's exit
 *   reclaims it.
 * - Every piece of Python work runs through py_run, the one place that takes and releases the GIL,
 *   turns an exception into one logged line and collects the slave's queued messages.
 * - The slave protocol: the methods of WC_SLAVE_METHODS (bridge.h), looked up once per slave.
 */
#include "bridge.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define AS_NAME(name) #name,
const char *const METHOD_NAMES[N_METHODS] = {WC_SLAVE_METHODS(AS_NAME)};
#undef AS_NAME

static int add_site_dirs(const char *python_path, char *error, size_t error_size) {
    if (!python_path || !*python_path) return 0;
    PyObject *site = PyImport_ImportModule("site");
    char *copy = site ? strdup(python_path) : NULL;
    if (!copy) {
        PyErr_Clear();
        Py_XDECREF(site);
        snprintf(error, error_size, "cannot import the site module (or out of memory)");
        return -1;
    }
    for (char *save = NULL, *dir = strtok_r(copy, ":", &save); dir; dir = strtok_r(NULL, ":", &save)) {
        PyObject *r = PyObject_CallMethod(site, "addsitedir", "s", dir);
        if (!r) PyErr_Clear();
        Py_XDECREF(r);
    }
    free(copy);
    Py_DECREF(site);
    return 0;
}

EXPORT int wc_start_runtime(const WcSetup *setup, char *error, size_t error_size) {
    if (Py_IsInitialized()) return 0;
    if (!setup->python_home) {
        snprintf(error, error_size, "Python is not running in this process and no runtime was given");
        return -1;
    }
    PyPreConfig preconfig; /* file names as UTF-8 whatever the host's locale (env -i: C) */
    PyPreConfig_InitIsolatedConfig(&preconfig);
    preconfig.utf8_mode = 1;
    PyStatus status = Py_PreInitialize(&preconfig);
    PyConfig config;
    PyConfig_InitIsolatedConfig(&config);
    config.write_bytecode = 0;
    config.install_signal_handlers = 0;
    config.site_import = 1;
    config.user_site_directory = 0;
    config.buffered_stdio = 0;
    /* This interpreter runs nothing but FMUs: Python warnings (numpy's RuntimeWarning, ...) stay
       off the host's stderr; the FMUs report every failure through the FMI logger. */
    if (!PyStatus_Exception(status)) status = PyWideStringList_Append(&config.warnoptions, L"ignore");
    if (!PyStatus_Exception(status)) status = PyConfig_SetBytesString(&config, &config.home, setup->python_home);
    if (!PyStatus_Exception(status)) status = Py_InitializeFromConfig(&config);
    PyConfig_Clear(&config);
    if (PyStatus_Exception(status)) {
        snprintf(error, error_size, "Python runtime at %.1000s does not start: %.500s", setup->python_home,
                 status.err_msg ? status.err_msg : "unknown error");
        return -1;
    }
    int rc = add_site_dirs(setup->python_path, error, error_size);
    PyEval_SaveThread(); /* release the GIL; every call takes it in py_run */
    return rc;
}

fmi2Status py_run(Inst *c, const char *where, PyWork work, void *ctx) {
    fmi2Status before = c->log.worst;
    c->log.worst = fmi2OK;
    PyGILState_STATE g = PyGILState_Ensure();
    int rc = work(c, ctx);
    if (rc == -1 || (rc == 0 && PyErr_Occurred())) {
        log_exception(c, where);
        rc = -1;
    } else {
        drain_queue(c);
    }
    PyGILState_Release(g);
    fmi2Status status = (rc != 0 || c->log.worst >= fmi2Error) ? fmi2Error : fmi2OK;
    if (before > c->log.worst) c->log.worst = before;
    return status;
}

void clear_slave(Inst *c) {
    if (c->slave && PyObject_HasAttrString(c->slave, HOOK_RELEASE)) {
        PyObject *r = PyObject_CallMethod(c->slave, HOOK_RELEASE, NULL);
        if (!r) log_exception(c, HOOK_RELEASE);
        Py_XDECREF(r);
        drain_queue(c);
    }
    for (int i = 0; i < N_METHODS; ++i) Py_CLEAR(c->m[i]);
    Py_CLEAR(c->queue);
    Py_CLEAR(c->slave);
}

static int by_key(const void *a, const void *b) {
    unsigned long long x = *(const unsigned long long *)a, y = *(const unsigned long long *)b;
    return x < y ? -1 : x > y;
}

/* The slave's variables (pythonfmu's `vars`: value reference -> variable of class Real, Integer,
   Boolean or String) as a sorted C table, so that value references are checked before Python. */
static int load_kinds(Inst *c) {
    free(c->kinds);
    c->kinds = NULL;
    c->n_kinds = 0;
    PyObject *vars = PyObject_GetAttrString(c->slave, "vars");
    if (!vars || !PyDict_Check(vars)) {
        Py_XDECREF(vars);
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "the slave's vars is not a dict");
        return -1;
    }
    size_t n = (size_t)PyDict_GET_SIZE(vars);
    c->kinds = (unsigned long long *)calloc(n ? n : 1, sizeof *c->kinds);
    if (!c->kinds) {
        Py_DECREF(vars);
        PyErr_NoMemory();
        return -1;
    }
    PyObject *key, *var;
    Py_ssize_t pos = 0;
    while (PyDict_Next(vars, &pos, &key, &var)) {
        unsigned long vr = PyLong_AsUnsignedLong(key);
        const char *kind = Py_TYPE(var)->tp_name;
        const char *dot = strrchr(kind, '.');
        kind = dot ? dot + 1 : kind;
        char letter = !strcmp(kind, "Real") ? 'R' : !strcmp(kind, "Integer") ? 'I' : !strcmp(kind, "Boolean") ? 'B'
                    : !strcmp(kind, "String") ? 'S' : 0;  /* (an enumeration is none of them) */
        if (PyErr_Occurred()) break;
        if (letter && vr <= 0xFFFFFFFFul) c->kinds[c->n_kinds++] = ((unsigned long long)vr << 8) | (unsigned char)letter;
    }
    Py_DECREF(vars);
    if (PyErr_Occurred()) return -1;
    qsort(c->kinds, c->n_kinds, sizeof *c->kinds, by_key);
    return 0;
}

long bad_reference(const Inst *c, const fmi2ValueReference vr[], size_t n, char kind) {
    for (size_t i = 0; i < n; ++i) {
        unsigned long long key = ((unsigned long long)vr[i] << 8) | (unsigned char)kind;
        if (!bsearch(&key, c->kinds, c->n_kinds, sizeof key, by_key)) return (long)i;
    }
    return -1;
}

int make_slave(Inst *c) {
    clear_slave(c);
    PyObject *args = PyTuple_New(0);
    PyObject *kwargs = Py_BuildValue("{s:s,s:s,s:O}", "instance_name", c->name, "resources", c->resources, "visible",
                                     c->visible ? Py_True : Py_False);
    c->slave = (args && kwargs) ? PyObject_Call(c->cls, args, kwargs) : NULL;
    Py_XDECREF(args);
    Py_XDECREF(kwargs);
    if (!c->slave) return -1;
    for (int i = 0; i < N_METHODS; ++i)
        if (!(c->m[i] = PyObject_GetAttrString(c->slave, METHOD_NAMES[i]))) return -1;
    if (load_kinds(c) != 0) return -1;
    c->max_step = INFINITY;
    if (PyObject_HasAttrString(c->slave, MAX_STEP)) {
        PyObject *bound = PyObject_GetAttrString(c->slave, MAX_STEP);
        double h = bound ? PyFloat_AsDouble(bound) : -1.0;
        Py_XDECREF(bound);
        if (PyErr_Occurred()) return -1;
        if (h > 0.0) c->max_step = h;
    }
    c->queue = PyObject_CallNoArgs(c->m[M__get_log_queue]);
    return c->queue ? 0 : -1;
}

/* The slave module: from sys.modules if an instance of this FMU (or of a copy) loaded it, else
   from resources/<module>.py by file location. The resources folder is on sys.path only while the
   module is executed (its own imports: the bundled `wavecat`, wavecat_fmu_support); sys.path is as
   before afterwards. Needs the GIL and the process's import lock. */
static PyObject *load_module(Inst *c) {
    PyObject *name = PyUnicode_FromString(c->module);
    if (!name) return NULL;
    PyObject *m = PyImport_GetModule(name);
    if (m || PyErr_Occurred()) {
        Py_DECREF(name);
        return m;
    }
    char file[4400];
    snprintf(file, sizeof file, "%s/%s.py", c->resources, c->module);
    PyObject *path = PySys_GetObject("path"); /* borrowed */
    PyObject *dir = PyUnicode_DecodeFSDefault(c->resources);
    PyObject *location = PyUnicode_DecodeFSDefault(file);
    PyObject *util = PyImport_ImportModule("importlib.util");
    PyObject *spec = (util && location) ? PyObject_CallMethod(util, "spec_from_file_location", "OO", name, location)
                                        : NULL;
    PyObject *module = (spec && spec != Py_None) ? PyObject_CallMethod(util, "module_from_spec", "O", spec) : NULL;
    int inserted = 0;
    if (module && path && PyList_Check(path) && dir && PyList_Insert(path, 0, dir) == 0) inserted = 1;
    PyObject *loader = (module && inserted) ? PyObject_GetAttrString(spec, "loader") : NULL;
    PyObject *modules = PyImport_GetModuleDict(); /* borrowed */
    PyObject *r = NULL;
    if (loader && PyDict_SetItem(modules, name, module) == 0) {
        r = PyObject_CallMethod(loader, "exec_module", "O", module);
        if (!r) { /* a module that failed to execute is not kept (as the import statement does) */
            PyObject *type, *value, *tb;
            PyErr_Fetch(&type, &value, &tb);
            if (PyDict_DelItem(modules, name) != 0) PyErr_Clear();
            PyErr_Restore(type, value, tb);
        }
    }
    if (inserted) { /* sys.path back as it was: our entry, wherever the module's code moved it */
        PyObject *type, *value, *tb;
        PyErr_Fetch(&type, &value, &tb);
        for (Py_ssize_t i = 0; i < PyList_GET_SIZE(path); ++i)
            if (PyList_GET_ITEM(path, i) == dir) {
                PySequence_DelItem(path, i);
                break;
            }
        PyErr_Clear();
        PyErr_Restore(type, value, tb);
    }
    if (!r && !PyErr_Occurred()) PyErr_Format(PyExc_ImportError, "no module %s in %s", c->module, c->resources);
    Py_XDECREF(r);
    Py_XDECREF(loader);
    Py_XDECREF(spec);
    Py_XDECREF(util);
    Py_XDECREF(location);
    Py_XDECREF(dir);
    Py_DECREF(name);
    if (!r) Py_CLEAR(module);
    return module;
}

int import_class(Inst *c, char *error, size_t error_size) {
    pthread_mutex_t *imports = c->process ? &c->process->imports : NULL;
    if (imports) { /* wait without the GIL: the thread that holds the lock may need it */
        Py_BEGIN_ALLOW_THREADS
        pthread_mutex_lock(imports);
        Py_END_ALLOW_THREADS
    }
    const char *step = "importing the slave module";
    int ok = 0;
    PyObject *module = load_module(c);
    if (module) {
        step = "finding the slave class";
        c->cls = PyObject_GetAttrString(module, c->class_name);
        Py_DECREF(module);
        if (c->cls) {
            step = "creating the slave";
            ok = make_slave(c) == 0;
        }
    }
    if (imports) pthread_mutex_unlock(imports);
    if (ok) return 0;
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
    return -1;
}

PyObject *vr_list(const fmi2ValueReference vr[], size_t n) {
    PyObject *list = PyList_New((Py_ssize_t)n);
    for (size_t i = 0; list && i < n; ++i) {
        PyObject *v = PyLong_FromUnsignedLong(vr[i]);
        if (!v) {
            Py_CLEAR(list);
            break;
        }
        PyList_SET_ITEM(list, (Py_ssize_t)i, v);
    }
    return list;
}

void var_name(Inst *c, fmi2ValueReference vr, char *out, size_t size) {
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
