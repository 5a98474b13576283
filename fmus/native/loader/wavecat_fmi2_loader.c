/*
 * wavecat FMI 2.0 loader (linux64): the FMU's binary, binaries/linux64/<modelIdentifier>.so.
 *
 * It has no Python symbols of its own, so any FMI host can load it. fmi2Instantiate:
 *
 * 1. checks its arguments: Co-Simulation only, a non-NULL instance name, the FMU's GUID, and a
 *    resourceLocation that is a file URI (RFC 8089: file:///p, file://localhost/p, file:/p;
 *    percent-encoded octets decoded, RFC 3986). Anything else: NULL and one log line.
 * 2. reads resources/wavecat_runtime.txt (written by the build: GUID, slave module and class,
 *    the build's Python), then finds a Python runtime, in this order:
 *      - the Python already running in the process (a Python host such as fmpy, libcosimpy,
 *        ecospy), if its version is the one the FMU was built for;
 *      - $WAVECAT_PYTHON_HOME, a Python installation prefix (libpython in <prefix>/lib);
 *      - the runtime bundled in the FMU, resources/python (make fmus-portable);
 *      - the Python the FMU was built with (its prefix and site-packages, from the build: a hint
 *        that holds on the build's machine);
 *      - a Python of that version whose site folders hold the modules the slave imports
 *        (`requires`), in the usual places: $VIRTUAL_ENV, $CONDA_PREFIX, pyenv, /usr/local, /usr
 *        (wavecat_search.c).
 *    $WAVECAT_PYTHON_PATH (':'-separated folders) adds site folders to any of them.
 *    libpython is loaded with global symbols (RTLD_GLOBAL), then the bridge
 *    (wavecat_fmi2_python.so beside this file), which runs the slave. If no runtime loads,
 *    fmi2Instantiate returns NULL and logs one line that says what was looked for and how to fix
 *    it.
 *    When the process runs another Python (or its Python cannot import the slave: numpy, scipy,
 *    control missing, another `wavecat`), or $WAVECAT_PROCESS=out asks for it, the instance runs in
 *    a worker process instead (wavecat_remote.c, wavecat_worker.c), with a warning that says why;
 *    $WAVECAT_PROCESS=in forbids that.
 * 3. forwards every other call to the bridge, or to the worker. Calls with a NULL instance return
 *    fmi2Error (fmi2FreeInstance(NULL) does nothing).
 */
#define _GNU_SOURCE
#include <dirent.h>
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fmi2Functions.h"
#include "common/wavecat_fmi2.h"
#include "remote/wavecat_remote.h"
#include "wavecat_search.h"
#include "common/wavecat_util.h"

#define ENGINE_FILE "wavecat_fmi2_python.so"
#define PROCESS_FILE "wavecat_process.so"
#define WORKER_FILE "wavecat_worker"
#define CONFIG_FILE "wavecat_runtime.txt"

#define DECLARE_POINTER(name) static name##TYPE *wc_##name;
WC_FUNCTIONS(DECLARE_POINTER)
#undef DECLARE_POINTER
static wc_start_runtime_fn wc_start_runtime;
static wc_instantiate_fn wc_instantiate;
static int bridge_loaded; /* written under the process's start-up lock, read after it */
static char chosen_home[4096];
static char chosen_path[8192];
static int chosen_home_set;

/* ---- messages ---------------------------------------------------------------------------------- */

static void report(const fmi2CallbackFunctions *f, fmi2String name, const char *fmt, ...) {
    if (!f || !f->logger) return;
    char text[6144];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    char *escaped = wc_escape_percent(text); /* a printf format that prints `text` */
    if (!escaped) return;
    f->logger(f->componentEnvironment, name ? name : "", fmi2Error, "logStatusError", escaped);
    free(escaped);
}

/* ---- the build's facts: resources/wavecat_runtime.txt -------------------------------------------- */

typedef struct {
    char guid[128];
    char module[256];
    char class_name[256];
    char python_version[32];
    char python_library[256];
    char python_home[4096];
    char python_path[8192];
    char requires[512]; /* the modules the slave imports, comma-separated (numpy,scipy,control) */
} Config;

static int read_config(const char *resources, Config *cfg, char *why, size_t why_size) {
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", resources, CONFIG_FILE);
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(why, why_size, "%s cannot be read: is resourceLocation this FMU's resources folder?", path);
        return 0;
    }
    memset(cfg, 0, sizeof *cfg);
    char line[9000];
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = '\0';
        char *eq = strchr(line, '=');
        if (!eq) continue;
        *eq = '\0';
        const char *key = line, *value = eq + 1;
#define KEY(k, field)                                                                               \
    if (strcmp(key, k) == 0) snprintf(cfg->field, sizeof cfg->field, "%s", value);
        KEY("guid", guid)
        KEY("module", module)
        KEY("class", class_name)
        KEY("python_version", python_version)
        KEY("python_library", python_library)
        KEY("python_home", python_home)
        KEY("python_path", python_path)
        KEY("requires", requires)
#undef KEY
    }
    fclose(f);
    if (!cfg->guid[0] || !cfg->module[0] || !cfg->class_name[0] || !cfg->python_version[0] ||
        !cfg->python_library[0]) {
        snprintf(why, why_size, "%s lacks guid, module, class, python_version or python_library", path);
        return 0;
    }
    return 1;
}

/* ---- the runtime --------------------------------------------------------------------------------- */

static int is_file(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static void append(char *buf, size_t size, const char *fmt, ...) {
    size_t len = strlen(buf);
    if (len >= size - 1) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf + len, size - len, fmt, ap);
    va_end(ap);
}

/* dlopen <home>/lib/<library> with global symbols; note the attempt in `tried`. */
/* A bundled runtime (make fmus-portable) carries the shared libraries its extension modules need
   beyond glibc (libffi for ctypes, ...) in <home>/lib/wavecat-deps. They are loaded first, so that
   the extension modules find them by soname among the loaded objects; a library that needs
   another of them loads in a later pass. */
static void preload_deps(const char *home) {
    char dir[4300];
    snprintf(dir, sizeof dir, "%s/lib/wavecat-deps", home);
    enum { MAX_DEPS = 64 };
    char *names[MAX_DEPS];
    int n = 0;
    DIR *d = opendir(dir);
    if (!d) return;
    struct dirent *e;
    while ((e = readdir(d)) && n < MAX_DEPS)
        if (e->d_name[0] != '.' && strstr(e->d_name, ".so")) names[n++] = strdup(e->d_name);
    closedir(d);
    int loaded[MAX_DEPS] = {0};
    for (int progress = 1, pass = 0; progress && pass < MAX_DEPS; ++pass) {
        progress = 0;
        for (int i = 0; i < n; ++i) {
            if (loaded[i] || !names[i]) continue;
            char path[4600];
            snprintf(path, sizeof path, "%s/%s", dir, names[i]);
            if (dlopen(path, RTLD_NOW | RTLD_GLOBAL)) loaded[i] = progress = 1;
        }
    }
    for (int i = 0; i < n; ++i) free(names[i]);
}

static int try_runtime(const char *label, const char *home, const char *lib, char *tried, size_t tried_size);

static int try_home(const char *label, const char *home, const Config *cfg, char *tried, size_t tried_size) {
    char lib[4500];
    snprintf(lib, sizeof lib, "%s/lib/%s", home, cfg->python_library);
    return try_runtime(label, home, lib, tried, tried_size);
}

/* dlopen the runtime's library `lib` (of the installation `home`) with global symbols. */
static int try_runtime(const char *label, const char *home, const char *lib, char *tried, size_t tried_size) {
    if (!is_file(lib)) {
        append(tried, tried_size, "%s%s (%s: no such file)", tried[0] ? "; " : "", label, lib);
        return 0;
    }
    preload_deps(home);
    if (!dlopen(lib, RTLD_NOW | RTLD_GLOBAL)) {
        const char *e = dlerror();
        append(tried, tried_size, "%s%s (%s: %s)", tried[0] ? "; " : "", label, lib, e ? e : "cannot be loaded");
        return 0;
    }
    snprintf(chosen_home, sizeof chosen_home, "%s", home);
    chosen_home_set = 1;
    return 1;
}

/* The path of a file beside this library (binaries/linux64/<file>). */
static int beside_me(const char *file, char *out, size_t size) {
    Dl_info info;
    if (!dladdr((void *)&beside_me, &info) || !info.dli_fname) return 0;
    snprintf(out, size, "%s", info.dli_fname);
    char *slash = strrchr(out, '/');
    size_t dir_len = slash ? (size_t)(slash - out + 1) : 0;
    snprintf(out + dir_len, size - dir_len, "%s", file);
    return 1;
}

static int load_bridge(char *why, size_t why_size) {
    char path[4200];
    if (!beside_me(ENGINE_FILE, path, sizeof path)) {
        snprintf(why, why_size, "the FMU's binary cannot locate itself");
        return 0;
    }
    void *bridge = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!bridge) {
        const char *e = dlerror();
        snprintf(why, why_size, "the bridge %s cannot be loaded: %s", path, e ? e : "unknown error");
        return 0;
    }
    wc_start_runtime = (wc_start_runtime_fn)dlsym(bridge, "wc_start_runtime");
    wc_instantiate = (wc_instantiate_fn)dlsym(bridge, "wc_instantiate");
    int complete = wc_start_runtime != NULL && wc_instantiate != NULL;
#define RESOLVE(name)                                                                               \
    wc_##name = (name##TYPE *)dlsym(bridge, "wc_" #name);                                           \
    complete = complete && wc_##name != NULL;
    WC_FUNCTIONS(RESOLVE)
#undef RESOLVE
    if (!complete) {
        snprintf(why, why_size, "the bridge %s lacks FMI functions", path);
        return 0;
    }
    return 1;
}

/* The process's one shared object, the same for every copy of this layer (wavecat_process.c): this
   copy's wavecat_process.so joins the global scope, and the first definition there is the one. A
   copy whose wavecat_process.so cannot be loaded uses an object of its own. */
static WcProcess own = {WC_PROCESS_VERSION, PTHREAD_MUTEX_INITIALIZER, PTHREAD_RECURSIVE_MUTEX_INITIALIZER_NP};

static WcProcess *process_object(void) {
    static WcProcess *shared;
    WcProcess *p = __atomic_load_n(&shared, __ATOMIC_ACQUIRE);
    if (!p) {
        p = (WcProcess *)dlsym(RTLD_DEFAULT, "wavecat_process_v1");
        char path[4200];
        if (!p && beside_me(PROCESS_FILE, path, sizeof path) && dlopen(path, RTLD_NOW | RTLD_GLOBAL | RTLD_NODELETE))
            p = (WcProcess *)dlsym(RTLD_DEFAULT, "wavecat_process_v1");
        if (!p || p->version != WC_PROCESS_VERSION) p = &own;
        __atomic_store_n(&shared, p, __ATOMIC_RELEASE);
    }
    return p;
}

/* The version number at the start of Py_GetVersion's text ("3.12.1 (main, ...)" -> "3.12.1"). */
static void version_number(const char *text, char *out, size_t size) {
    size_t n = strcspn(text, " ");
    snprintf(out, size, "%.*s", (int)(n < 40 ? n : 40), text);
}

/* Find a runtime and load the bridge, once per process. */
static int prepare(const Config *cfg, const char *resources, char *why, size_t why_size, int *foreign) {
    int ok = 1;
    if (__atomic_load_n(&bridge_loaded, __ATOMIC_ACQUIRE)) return 1;
    pthread_mutex_t *lock = &process_object()->startup;
    pthread_mutex_lock(lock);
    if (bridge_loaded) goto done;
    char tried[4096] = "";
    const char *(*version)(void) = (const char *(*)(void))dlsym(RTLD_DEFAULT, "Py_GetVersion");
    chosen_home_set = 0;
    if (version) {
        const char *v = version();
        size_t n = strlen(cfg->python_version);
        if (!(strncmp(v, cfg->python_version, n) == 0 && v[n] == '.')) {
            char running[48];
            version_number(v, running, sizeof running);
            snprintf(why, why_size,
                     "this FMU runs in process in a Python %s host (with numpy, scipy and control), but this "
                     "process runs Python %s", cfg->python_version, running);
            *foreign = 1;
            ok = 0;
            goto done;
        }
        Dl_info info; /* the running runtime's prefix, in case it is loaded but not initialized */
        if (dladdr((void *)version, &info) && info.dli_fname) {
            char home[4096];
            snprintf(home, sizeof home, "%s", info.dli_fname);
            for (int up = 0; up < 2; ++up) {
                char *s = strrchr(home, '/');
                if (s) *s = '\0';
            }
            snprintf(chosen_home, sizeof chosen_home, "%s", home[0] ? home : cfg->python_home);
            chosen_home_set = 1;
        }
        snprintf(chosen_path, sizeof chosen_path, "%s", cfg->python_path);
    } else {
        const char *override = getenv("WAVECAT_PYTHON_HOME");
        char bundled[4200];
        snprintf(bundled, sizeof bundled, "%s/python", resources);
        int found = 0;
        if (override && *override) {
            found = try_home("$WAVECAT_PYTHON_HOME", override, cfg, tried, sizeof tried);
            if (!found) {
                snprintf(why, why_size, "no Python %s runtime: %s. Set WAVECAT_PYTHON_HOME to the prefix of a Python "
                         "%s installation (the folder with lib/%s), or unset it", cfg->python_version, tried,
                         cfg->python_version, cfg->python_library);
                ok = 0;
                goto done;
            }
            snprintf(chosen_path, sizeof chosen_path, "%s", "");
        } else {
            append(tried, sizeof tried, "$WAVECAT_PYTHON_HOME (not set)");
        }
        if (!found && (found = try_home("the runtime bundled in the FMU", bundled, cfg, tried, sizeof tried)))
            snprintf(chosen_path, sizeof chosen_path, "%s", "");
        if (!found && cfg->python_home[0] &&
            (found = try_home("the Python the FMU was built with", cfg->python_home, cfg, tried, sizeof tried)))
            snprintf(chosen_path, sizeof chosen_path, "%s", cfg->python_path);
        if (!found) { /* a Python of this version with the modules the slave imports, in the usual places */
            static WcRuntime rt; /* large: not on the host's stack; under the start-up lock */
            char places[3000] = "";
            const char *modules = cfg->requires[0] ? cfg->requires : "numpy,scipy,control";
            if (wc_find_runtime(cfg->python_version, cfg->python_library, modules, &rt, places, sizeof places))
                found = try_runtime(rt.label, rt.home, rt.library, tried, sizeof tried);
            else
                append(tried, sizeof tried, "; the usual places: %s", places[0] ? places : "none present");
            if (found) snprintf(chosen_path, sizeof chosen_path, "%s", rt.path);
        }
        if (!found) {
            snprintf(why, why_size,
                     "no Python %s runtime found: looked for %s. Fix: install Python %s with numpy, scipy and "
                     "control and set WAVECAT_PYTHON_HOME to its prefix (and WAVECAT_PYTHON_PATH to its "
                     "site-packages), or use the FMU with the runtime inside (make fmus-portable)",
                     cfg->python_version, tried, cfg->python_version);
            ok = 0;
            goto done;
        }
    }
    const char *extra = getenv("WAVECAT_PYTHON_PATH");
    if (extra && *extra) {
        char joined[sizeof chosen_path];
        snprintf(joined, sizeof joined, "%s%s%s", extra, chosen_path[0] ? ":" : "", chosen_path);
        snprintf(chosen_path, sizeof chosen_path, "%s", joined);
    }
    ok = load_bridge(why, why_size);
    if (ok) {
        WcSetup start = {.python_home = chosen_home_set ? chosen_home : NULL, .python_path = chosen_path};
        ok = wc_start_runtime(&start, why, why_size) == 0;
    }
    if (ok) __atomic_store_n(&bridge_loaded, 1, __ATOMIC_RELEASE);
done:
    pthread_mutex_unlock(lock);
    return ok;
}

/* ---- out of process ------------------------------------------------------------------------------ */

static fmi2Component out_of_process(const Config *cfg, fmi2String name, fmi2String guid, fmi2String uri,
                                    const fmi2CallbackFunctions *f, fmi2Boolean visible, fmi2Boolean logging,
                                    const char *why) {
    (void)cfg;
    char loader[4200], worker[4200], error[6000];
    Dl_info info;
    if (!dladdr((void *)&out_of_process, &info) || !info.dli_fname || !beside_me(WORKER_FILE, worker, sizeof worker)) {
        report(f, name, "%s: fmi2Instantiate: %s; and the FMU's binary cannot locate itself to start a worker", name,
               why);
        return NULL;
    }
    snprintf(loader, sizeof loader, "%s", info.dli_fname);
    fmi2Component c = remote_instantiate(loader, worker, name, guid, uri, f, visible, logging, why, error, sizeof error);
    if (!c) report(f, name, "%s: fmi2Instantiate: %s; out of process: %s", name, why, error);
    return c;
}

/* ---- FMI 2.0 ------------------------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String guid,
                                          fmi2String resourceLocation, const fmi2CallbackFunctions *functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn) {
    const fmi2CallbackFunctions *f = functions;
    if (!instanceName || !*instanceName) {
        report(f, instanceName, "wavecat: fmi2Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        report(f, instanceName,
               "%s: fmi2Instantiate: fmuType %d is not fmi2CoSimulation (1): this FMU implements FMI 2.0 "
               "Co-Simulation only", instanceName, (int)fmuType);
        return NULL;
    }
    if ((visible != fmi2True && visible != fmi2False) || (loggingOn != fmi2True && loggingOn != fmi2False)) {
        report(f, instanceName, "%s: fmi2Instantiate: visible = %d and loggingOn = %d must be fmi2True (1) or "
               "fmi2False (0)", instanceName, visible, loggingOn);
        return NULL;
    }
    char resources[4096];
    const char *why = NULL;
    if (!wc_uri_to_path(resourceLocation, resources, sizeof resources, &why)) {
        report(f, instanceName, "%s: fmi2Instantiate: resourceLocation '%.1000s' is not usable: %s", instanceName,
               resourceLocation ? resourceLocation : "(null)", why);
        return NULL;
    }
    Config cfg;
    char reason[6000];
    if (!read_config(resources, &cfg, reason, sizeof reason)) {
        report(f, instanceName, "%s: fmi2Instantiate: %s", instanceName, reason);
        return NULL;
    }
    if (!guid || strcmp(guid, cfg.guid) != 0) {
        report(f, instanceName, "%s: fmi2Instantiate: GUID '%.200s' is not this FMU's GUID '%s' (modelDescription.xml "
               "and binary do not belong together)", instanceName, guid ? guid : "(null)", cfg.guid);
        return NULL;
    }
    const char *mode = getenv("WAVECAT_PROCESS");
    int out = mode && strcmp(mode, "out") == 0, in_only = mode && strcmp(mode, "in") == 0;
    if (mode && *mode && !out && !in_only) {
        report(f, instanceName, "%s: fmi2Instantiate: WAVECAT_PROCESS = '%.100s' is invalid: must be 'in' (in this "
               "process only), 'out' (in a worker process) or unset (in process when this process can serve the "
               "FMU, else out of process)", instanceName, mode);
        return NULL;
    }
    if (out) return out_of_process(&cfg, instanceName, guid, resourceLocation, functions, visible, loggingOn,
                                   "WAVECAT_PROCESS=out");
    int foreign = 0;
    if (!prepare(&cfg, resources, reason, sizeof reason, &foreign)) {
        if (foreign && !in_only)
            return out_of_process(&cfg, instanceName, guid, resourceLocation, functions, visible, loggingOn, reason);
        report(f, instanceName, "%s: fmi2Instantiate: %s%s", instanceName, reason,
               foreign ? " (WAVECAT_PROCESS=in forbids a worker process)" : "");
        return NULL;
    }
    WcSetup setup = {
        .instance_name = instanceName,
        .guid = cfg.guid,
        .resources = resources,
        .module = cfg.module,
        .class_name = cfg.class_name,
        .python_home = chosen_home_set ? chosen_home : NULL,
        .python_path = chosen_path,
        .functions = functions,
        .process = process_object(),
        .visible = visible,
        .logging_on = loggingOn,
    };
    fmi2Component c = wc_instantiate(&setup, reason, sizeof reason);
    if (c) return c;
    /* the Python of this process lacks what the slave imports (numpy, scipy, control; or holds
       another `wavecat`): a worker process with the FMU's own runtime can serve it */
    if (!in_only && strstr(reason, "importing the slave module")) {
        char why[6200];
        snprintf(why, sizeof why, "in this process, %s", reason);
        return out_of_process(&cfg, instanceName, guid, resourceLocation, functions, visible, loggingOn, why);
    }
    report(f, instanceName, "%s: fmi2Instantiate: %s", instanceName, reason);
    return NULL;
}

void fmi2FreeInstance(fmi2Component c) {
    if (remote_owns(c)) remote_fmi2FreeInstance(c);
    else if (c && bridge_loaded) wc_fmi2FreeInstance(c);
}

#define FORWARD(name, params, args)                                                                 \
    fmi2Status name params {                                                            \
        if (remote_owns(c)) return remote_##name args;                                              \
        if (!c || !bridge_loaded) return fmi2Error;                                                 \
        return wc_##name args;                                                                      \
    }

FORWARD(fmi2SetDebugLogging, (fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]), (c, on, n, cat))
FORWARD(fmi2SetupExperiment, (fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real t1),
        (c, td, tol, t0, sd, t1))
FORWARD(fmi2EnterInitializationMode, (fmi2Component c), (c))
FORWARD(fmi2ExitInitializationMode, (fmi2Component c), (c))
FORWARD(fmi2Terminate, (fmi2Component c), (c))
FORWARD(fmi2Reset, (fmi2Component c), (c))
FORWARD(fmi2GetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]), (c, vr, n, v))
FORWARD(fmi2GetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]), (c, vr, n, v))
FORWARD(fmi2GetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]), (c, vr, n, v))
FORWARD(fmi2GetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]), (c, vr, n, v))
FORWARD(fmi2SetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]), (c, vr, n, v))
FORWARD(fmi2SetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]),
        (c, vr, n, v))
FORWARD(fmi2SetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]),
        (c, vr, n, v))
FORWARD(fmi2SetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]),
        (c, vr, n, v))
FORWARD(fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))
FORWARD(fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate s), (c, s))
FORWARD(fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))
FORWARD(fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t *n), (c, s, n))
FORWARD(fmi2SerializeFMUstate, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n), (c, s, b, n))
FORWARD(fmi2DeSerializeFMUstate, (fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s), (c, b, n, s))
FORWARD(fmi2GetDirectionalDerivative,
        (fmi2Component c, const fmi2ValueReference vu[], size_t nu, const fmi2ValueReference vk[], size_t nk,
         const fmi2Real dk[], fmi2Real du[]),
        (c, vu, nu, vk, nk, dk, du))
FORWARD(fmi2SetRealInputDerivatives,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]),
        (c, vr, n, o, v))
FORWARD(fmi2GetRealOutputDerivatives,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]),
        (c, vr, n, o, v))
FORWARD(fmi2DoStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean ns), (c, t, h, ns))
FORWARD(fmi2CancelStep, (fmi2Component c), (c))
FORWARD(fmi2GetStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Status *v), (c, k, v))
FORWARD(fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Real *v), (c, k, v))
FORWARD(fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Integer *v), (c, k, v))
FORWARD(fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v), (c, k, v))
FORWARD(fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind k, fmi2String *v), (c, k, v))
