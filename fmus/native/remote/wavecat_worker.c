/*
 * wavecat native FMI 2.0 layer: the worker process of out-of-process execution.
 *
 *   wavecat_worker LOADER.so        (socket to the host on fd 3)
 *
 * It is started by an FMU's loader (wavecat_remote.c) when the host's Python cannot serve the FMU
 * (another version, a missing package) or when WAVECAT_PROCESS=out asks for it. It loads that same
 * loader in a process of its own, with no Python running (so the loader starts a runtime as in any
 * C host: $WAVECAT_PYTHON_HOME, the one bundled in the FMU, the build's: docs/fmus.md), hosts
 * one instance and serves the FMI calls the host forwards, one request and one reply each
 * (wavecat_wire.h). The reply carries the messages the instance logged during the call, in order,
 * for the host's logger. It ends when the host frees the instance or closes the socket (the host
 * died), and never runs anything else.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2Functions.h"
#include "wavecat_channel.h"
#include "wavecat_wire.h"

#define FD 3

#define WORKER_FUNCTIONS(X)                                                                           \
    X(fmi2Instantiate) X(fmi2FreeInstance) X(fmi2SetDebugLogging) X(fmi2SetupExperiment)              \
    X(fmi2EnterInitializationMode) X(fmi2ExitInitializationMode) X(fmi2Terminate) X(fmi2Reset)       \
    X(fmi2GetReal) X(fmi2GetInteger) X(fmi2GetBoolean) X(fmi2GetString) X(fmi2SetReal)                \
    X(fmi2SetInteger) X(fmi2SetBoolean) X(fmi2SetString) X(fmi2GetFMUstate) X(fmi2SetFMUstate)       \
    X(fmi2FreeFMUstate) X(fmi2SerializedFMUstateSize) X(fmi2SerializeFMUstate)                       \
    X(fmi2DeSerializeFMUstate) X(fmi2DoStep) X(fmi2CancelStep) X(fmi2GetStatus) X(fmi2GetRealStatus) \
    X(fmi2GetIntegerStatus) X(fmi2GetBooleanStatus) X(fmi2GetStringStatus)                           \
    X(fmi2GetDirectionalDerivative) X(fmi2SetRealInputDerivatives) X(fmi2GetRealOutputDerivatives)
#define DECLARE(name) static name##TYPE *f_##name;
WORKER_FUNCTIONS(DECLARE)
#undef DECLARE

static WcBuf logs;      /* the messages of the current call */
static uint32_t n_logs, dropped; /* at most WC_MAX_LOGS - 1 of them, and how many more there were */
static fmi2Component instance;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env, (void)name;
    char text[8192];
    va_list ap;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message ? message : "", ap);
    va_end(ap);
    if (n_logs >= WC_MAX_LOGS - 1) { /* a flood: the host takes WC_MAX_LOGS per reply, the last saying so */
        ++dropped;
        return;
    }
    wc_put_i32(&logs, (int32_t)status);
    wc_put_str(&logs, category ? category : "");
    wc_put_str(&logs, text);
    ++n_logs;
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

/* Value arrays of a request: n, the value references, and (set*) the values. */
typedef struct {
    size_t n;
    const fmi2ValueReference *vr;
} Refs;

static Refs get_refs(WcRd *r) {
    Refs refs;
    refs.n = (size_t)wc_get_u64(r);
    size_t bytes;
    refs.vr = (const fmi2ValueReference *)wc_get_blob(r, &bytes);
    if (refs.vr && bytes != refs.n * sizeof *refs.vr) r->failed = 1;
    return refs;
}

/* Copy the values of a blob to aligned memory (NULL stays NULL); free with free(). */
static void *values(WcRd *r, size_t n, size_t size) {
    size_t bytes;
    const void *p = wc_get_blob(r, &bytes);
    if (!p) return NULL;
    if (bytes != n * size) {
        r->failed = 1;
        return NULL;
    }
    void *copy = malloc(bytes ? bytes : 1);
    if (copy) memcpy(copy, p, bytes);
    return copy;
}

static fmi2Status serve(WcOp op, WcRd *r, WcBuf *out) {
    fmi2Component c = instance;
    switch (op) {
    case OP_INSTANTIATE: {
        const char *name = wc_get_str(r), *guid = wc_get_str(r), *uri = wc_get_str(r);
        int visible = wc_get_i32(r), logging = wc_get_i32(r);
        if (r->failed || instance) return fmi2Error;
        instance = f_fmi2Instantiate(name, fmi2CoSimulation, guid, uri, &callbacks, visible, logging);
        return instance ? fmi2OK : fmi2Error;
    }
    case OP_DEBUG: {
        int on = wc_get_i32(r);
        size_t n = (size_t)wc_get_u64(r);
        int null = wc_get_i32(r);
        if (r->failed || n > 100000) return fmi2Error;
        const char **cats = (n && !null) ? calloc(n, sizeof *cats) : NULL;
        for (size_t i = 0; cats && i < n; ++i) cats[i] = wc_get_str(r);
        fmi2Status s = r->failed ? fmi2Error : f_fmi2SetDebugLogging(c, on, n, null ? NULL : cats);
        free(cats);
        return s;
    }
    case OP_SETUP: {
        int td = wc_get_i32(r);
        double tol = wc_get_f64(r), t0 = wc_get_f64(r);
        int sd = wc_get_i32(r);
        double t1 = wc_get_f64(r);
        return f_fmi2SetupExperiment(c, td, tol, t0, sd, t1);
    }
    case OP_ENTER: return f_fmi2EnterInitializationMode(c);
    case OP_EXIT: return f_fmi2ExitInitializationMode(c);
    case OP_TERMINATE: return f_fmi2Terminate(c);
    case OP_RESET: return f_fmi2Reset(c);
    case OP_CANCEL: return f_fmi2CancelStep(c);
    case OP_DO_STEP: {
        double t = wc_get_f64(r), h = wc_get_f64(r);
        int ns = wc_get_i32(r);
        return f_fmi2DoStep(c, t, h, ns);
    }
    case OP_GET_REAL:
    case OP_GET_INTEGER:
    case OP_GET_BOOLEAN:
    case OP_GET_STRING: {
        Refs refs = get_refs(r);
        int null = wc_get_i32(r);
        if (r->failed || refs.n > (1u << 24)) return fmi2Error;
        size_t size = op == OP_GET_REAL ? sizeof(fmi2Real) : op == OP_GET_STRING ? sizeof(fmi2String) : sizeof(int);
        void *v = null ? NULL : calloc(refs.n ? refs.n : 1, size);
        fmi2Status s;
        if (op == OP_GET_REAL) s = f_fmi2GetReal(c, refs.vr, refs.n, (fmi2Real *)v);
        else if (op == OP_GET_INTEGER) s = f_fmi2GetInteger(c, refs.vr, refs.n, (fmi2Integer *)v);
        else if (op == OP_GET_BOOLEAN) s = f_fmi2GetBoolean(c, refs.vr, refs.n, (fmi2Boolean *)v);
        else s = f_fmi2GetString(c, refs.vr, refs.n, (fmi2String *)v);
        if (s <= fmi2Warning && v) {
            if (op == OP_GET_STRING)
                for (size_t i = 0; i < refs.n; ++i) wc_put_str(out, ((fmi2String *)v)[i]);
            else
                wc_put(out, v, refs.n * size);
        }
        free(v);
        return s;
    }
    case OP_SET_REAL:
    case OP_SET_INTEGER:
    case OP_SET_BOOLEAN: {
        Refs refs = get_refs(r);
        void *v = values(r, refs.n, op == OP_SET_REAL ? sizeof(fmi2Real) : sizeof(int));
        fmi2Status s = fmi2Error;
        if (!r->failed) {
            if (op == OP_SET_REAL) s = f_fmi2SetReal(c, refs.vr, refs.n, (const fmi2Real *)v);
            else if (op == OP_SET_INTEGER) s = f_fmi2SetInteger(c, refs.vr, refs.n, (const fmi2Integer *)v);
            else s = f_fmi2SetBoolean(c, refs.vr, refs.n, (const fmi2Boolean *)v);
        }
        free(v);
        return s;
    }
    case OP_SET_STRING: {
        Refs refs = get_refs(r);
        int null = wc_get_i32(r);
        if (r->failed || refs.n > (1u << 24)) return fmi2Error;
        fmi2String *v = null ? NULL : calloc(refs.n ? refs.n : 1, sizeof *v);
        for (size_t i = 0; v && i < refs.n; ++i) v[i] = wc_get_str(r);
        fmi2Status s = r->failed ? fmi2Error : f_fmi2SetString(c, refs.vr, refs.n, v);
        free(v);
        return s;
    }
    case OP_GET_STATE: {
        int null = wc_get_i32(r);
        fmi2FMUstate state = (fmi2FMUstate)(uintptr_t)wc_get_u64(r);
        fmi2Status s = f_fmi2GetFMUstate(c, null ? NULL : &state);
        wc_put_u64(out, (uint64_t)(uintptr_t)state);
        return s;
    }
    case OP_SET_STATE: return f_fmi2SetFMUstate(c, (fmi2FMUstate)(uintptr_t)wc_get_u64(r));
    case OP_FREE_STATE: {
        fmi2FMUstate state = (fmi2FMUstate)(uintptr_t)wc_get_u64(r);
        return f_fmi2FreeFMUstate(c, &state);
    }
    case OP_STATE_SIZE: {
        size_t size = 0;
        fmi2FMUstate state = (fmi2FMUstate)(uintptr_t)wc_get_u64(r);
        int null = wc_get_i32(r);
        fmi2Status s = f_fmi2SerializedFMUstateSize(c, state, null ? NULL : &size);
        wc_put_u64(out, size);
        return s;
    }
    case OP_SERIALIZE: {
        fmi2FMUstate state = (fmi2FMUstate)(uintptr_t)wc_get_u64(r);
        size_t size = (size_t)wc_get_u64(r);
        int null = wc_get_i32(r);
        if (r->failed || size > (1u << 30)) return fmi2Error;
        fmi2Byte *bytes = null ? NULL : malloc(size ? size : 1);
        fmi2Status s = (bytes || null) ? f_fmi2SerializeFMUstate(c, state, bytes, size) : fmi2Error;
        if (s <= fmi2Warning) wc_put_blob(out, bytes, size);
        free(bytes);
        return s;
    }
    case OP_DESERIALIZE: {
        size_t n;
        const void *bytes = wc_get_blob(r, &n);
        size_t size = (size_t)wc_get_u64(r);
        int null = wc_get_i32(r);
        fmi2FMUstate state = NULL;
        if (bytes) size = n; /* (a NULL array keeps the host's size: the bridge says what is wrong) */
        fmi2Status s = r->failed ? fmi2Error
                                 : f_fmi2DeSerializeFMUstate(c, (const fmi2Byte *)bytes, size, null ? NULL : &state);
        wc_put_u64(out, (uint64_t)(uintptr_t)state);
        return s;
    }
    case OP_STATUS: {
        int which = wc_get_i32(r), kind = wc_get_i32(r), null = wc_get_i32(r);
        fmi2Status s, vs = fmi2OK;
        fmi2Real vr = 0.0;
        fmi2Integer vi = 0;
        fmi2Boolean vb = fmi2False;
        fmi2String vstr = NULL;
        switch (which) {
        case 'S': s = f_fmi2GetStatus(c, (fmi2StatusKind)kind, null ? NULL : &vs); break;
        case 'R': s = f_fmi2GetRealStatus(c, (fmi2StatusKind)kind, null ? NULL : &vr); break;
        case 'I': s = f_fmi2GetIntegerStatus(c, (fmi2StatusKind)kind, null ? NULL : &vi); break;
        case 'B': s = f_fmi2GetBooleanStatus(c, (fmi2StatusKind)kind, null ? NULL : &vb); break;
        default: s = f_fmi2GetStringStatus(c, (fmi2StatusKind)kind, null ? NULL : &vstr); break;
        }
        wc_put_i32(out, (int32_t)vs);
        wc_put_f64(out, vr);
        wc_put_i32(out, vi);
        wc_put_i32(out, vb);
        wc_put_str(out, vstr);
        return s;
    }
    case OP_UNSUPPORTED: {
        int which = wc_get_i32(r);
        if (which == 0) return f_fmi2GetDirectionalDerivative(c, NULL, 0, NULL, 0, NULL, NULL);
        if (which == 1) return f_fmi2SetRealInputDerivatives(c, NULL, 0, NULL, NULL);
        return f_fmi2GetRealOutputDerivatives(c, NULL, 0, NULL, NULL);
    }
    default: return fmi2Error;
    }
}

int main(int argc, char **argv) {
    signal(SIGPIPE, SIG_IGN);
    if (argc != 2) {
        fprintf(stderr, "usage: wavecat_worker LOADER.so (started by an FMU's binary, socket on fd 3)\n");
        return 2;
    }
    setenv("WAVECAT_PROCESS", "in", 1); /* this process serves the instance itself */
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    WcBuf req = {0}, out = {0}, reply = {0};
    wc_put_u32(&reply, WC_WIRE_VERSION);
    wc_put_i32(&reply, (int32_t)getpid());
    wc_put_str(&reply, lib ? "" : dlerror());
    int complete = lib != NULL;
#define RESOLVE(name)                                                                                 \
    f_##name = lib ? (name##TYPE *)dlsym(lib, #name) : NULL;                                          \
    complete = complete && f_##name;
    WORKER_FUNCTIONS(RESOLVE)
#undef RESOLVE
    wc_put_i32(&reply, complete);
    WcChannel channel = {0};
    WcLink link = {FD, NULL};
    if (wc_channel_attach(&channel, WC_CHANNEL_FD) == 0) { /* else: the socket alone */
        link.channel = &channel;
        wc_channel_keep_apart(&channel);
    }
    close(WC_CHANNEL_FD);
    wc_put_i32(&reply, link.channel != NULL);
    if (wc_send(FD, &reply) != 0 || !complete) return 3;
    for (WcOp op = OP_HELLO;;) {
        if (wc_link_recv(&link, &req, -1, (size_t)-1, op) != 0) break; /* the host is gone, or freed the instance */
        WcRd r = {req.data, req.len, 0};
        op = (WcOp)wc_get_u32(&r);
        if (op == OP_FREE) break;
        wc_buf_reset(&logs);
        wc_buf_reset(&out);
        n_logs = dropped = 0;
        fmi2Status s = serve(op, &r, &out);
        if (r.failed) {
            logger(NULL, "", fmi2Error, "logStatusError", "wavecat worker: a malformed request (operation %d)", (int)op);
            s = fmi2Error;
        }
        if (dropped) {
            char note[160];
            snprintf(note, sizeof note, "%u more messages of this call were dropped: a reply carries at most %u",
                     dropped, WC_MAX_LOGS);
            wc_put_i32(&logs, (int32_t)fmi2Warning);
            wc_put_str(&logs, "logStatusWarning");
            wc_put_str(&logs, note);
            ++n_logs;
        }
        wc_buf_reset(&reply);
        wc_put_u32(&reply, n_logs);
        wc_put(&reply, logs.data, logs.len);
        wc_put_i32(&reply, (int32_t)s);
        wc_put(&reply, out.data, out.len);
        if (wc_link_send(&link, &reply) != 0) break;
    }
    if (instance) f_fmi2FreeInstance(instance);
    _exit(0); /* the runtime is never finalized (docs/fmus.md) */
}
