/*
 * wavecat native FMI 2.0 layer: out-of-process execution, the host's side.
 *
 * One worker process per instance (isolation, and the simplest story for FMU states: they live in
 * the worker, the host holds handles to them). remote_instantiate starts the worker
 * (binaries/linux64/wavecat_worker, through the dynamic loader if the FMU's extraction dropped its
 * run bit) with a Unix socket on its fd 3 and its stdout/stderr in an anonymous memory file, and
 * every FMI call is one request and one reply (wavecat_wire.h). The host sees FMI 2.0 unchanged:
 * the same statuses, and the instance's messages passed to the host's logger from the host's own
 * thread, in the order they were made, after the reply arrived (so the logger may call the instance
 * again, as in process).
 *
 * A worker that dies (a signal, an exit) or does not answer within $WAVECAT_WORKER_TIMEOUT seconds
 * (default 600; 0: no limit; a worker past it is killed) makes that call fmi2Error with a line
 * naming the instance, the call and what happened (the signal or exit code and the worker's last
 * output); every later call on the instance is fmi2Error, and fmi2FreeInstance cleans up. Start-up
 * (the worker's first frame and fmi2Instantiate) has its own bound, $WAVECAT_WORKER_START_TIMEOUT
 * (default 60 s). The worker is not trusted: a reply that does not answer its request exactly (too
 * short, too long, a first frame over WC_MAX_HELLO bytes, more than WC_MAX_LOGS messages, a frame
 * longer than the reply can be) is refused at once, the call fmi2Error, the worker killed, and the
 * instance unusable; never fmi2OK with values unwritten. Arguments the bridge refuses in process
 * (a state's bytes, a count of values over WC_MAX_VALUES) are refused here, before they are sent,
 * with the in-process message, and the instance goes on. Sockets
 * are close-on-exec, so a worker holds no other worker's socket: when the host dies, its workers
 * read the end of their socket and exit.
 */
#define _GNU_SOURCE
#include "wavecat_remote.h"

#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "wavecat_channel.h"
#include "common/wavecat_util.h"
#include "wavecat_wire.h"

extern char **environ;

#define REMOTE_MAGIC 0x5743524du /* "WCRM" */
#define MAX_DEPTH 8
#define DYNAMIC_LOADER "/lib64/ld-linux-x86-64.so.2" /* the x86-64 ABI's program interpreter */

typedef struct RState {
    struct RState *next;
    uint64_t id; /* the worker's pointer */
} RState;

typedef struct {
    uint32_t magic;
    char *name, *guid;
    int starting; /* the worker's start-up: its first frame and fmi2Instantiate, under the start-up bound */
    fmi2CallbackFunctions cb;
    pid_t pid;
    int fd, out_fd; /* the socket; the worker's stdout and stderr */
    WcChannel channel; /* the shared-memory channel (its base NULL: frames on the socket alone) */
    WcLink link;
    int dead;       /* the worker is gone: every call is fmi2Error */
    char death[1024];
    int depth, doomed;
    RState *states;
    WcBuf req;
    WcBuf replies[MAX_DEPTH + 1];      /* a reply per call depth: strings of fmi2GetString point into it */
    fmi2String *strings[MAX_DEPTH + 1];
} Remote;

static WcLive live = WC_LIVE_INIT;

int remote_owns(fmi2Component c) { return wc_live_has(&live, c); } /* in-process hosts: one load */

static int add_live(Remote *r) { return wc_live_add(&live, r); }

static int remove_live(Remote *r) { return wc_live_remove(&live, r); }

static void say(const fmi2CallbackFunctions *cb, const char *name, fmi2Status status, const char *fmt, ...) {
    if (!cb || !cb->logger) return;
    char text[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    char *escaped = wc_escape_percent(text);
    if (!escaped) return;
    const char *category = status >= fmi2Error ? "logStatusError" : status == fmi2Warning ? "logStatusWarning" : "logAll";
    cb->logger(cb->componentEnvironment, name, status, category, escaped);
    free(escaped);
}

static int timeout_ms(void) {
    const char *t = getenv("WAVECAT_WORKER_TIMEOUT");
    double s = t && *t ? strtod(t, NULL) : 600.0;
    return s > 0.0 ? (s * 1000.0 > 2e9 ? 2000000000 : (int)(s * 1000.0)) : -1;
}

static int start_timeout_ms(void) {
    const char *t = getenv("WAVECAT_WORKER_START_TIMEOUT");
    double s = t && *t ? strtod(t, NULL) : 60.0;
    return s > 0.0 ? (s * 1000.0 > 2e9 ? 2000000000 : (int)(s * 1000.0)) : -1;
}

#define MAX_REPLY (1u << 30) /* the wire's own bound on a frame */

/* The worker's last output (its stderr and stdout), for a message. */
static void last_output(Remote *r, char *out, size_t size) {
    out[0] = '\0';
    off_t end = lseek(r->out_fd, 0, SEEK_END);
    if (end <= 0) return;
    off_t start = end > 600 ? end - 600 : 0;
    ssize_t n = pread(r->out_fd, out, size - 1 < 600 ? size - 1 : 600, start);
    if (n <= 0) return;
    out[n] = '\0';
    for (char *p = out; *p; ++p)
        if (*p == '\n' || *p == '\r') *p = ' ';
}

/* How the worker ended (it is reaped here), after its socket failed or it was killed. */
static void reap(Remote *r, char *out, size_t size) {
    int status = 0;
    pid_t got = 0;
    for (int i = 0; i < 200 && (got = waitpid(r->pid, &status, WNOHANG)) == 0; ++i) {
        struct timespec ms10 = {0, 10000000};
        nanosleep(&ms10, NULL);
    }
    if (got == 0) { /* alive with a closed socket: stop it */
        kill(r->pid, SIGKILL);
        got = waitpid(r->pid, &status, 0);
    }
    if (got == r->pid && WIFSIGNALED(status))
        snprintf(out, size, "killed by signal %d (%s)", WTERMSIG(status), strsignal(WTERMSIG(status)));
    else if (got == r->pid && WIFEXITED(status))
        snprintf(out, size, "exited with code %d", WEXITSTATUS(status));
    else
        snprintf(out, size, "ended (its exit status was collected by the host)");
}

static void mark_dead(Remote *r, const char *fn, const char *what) {
    char how[128], tail[601];
    reap(r, how, sizeof how);
    last_output(r, tail, sizeof tail);
    snprintf(r->death, sizeof r->death, "the worker process (pid %d) %s during %s, %s%s%s", (int)r->pid, what, fn, how,
             tail[0] ? "; its last output: " : "", tail);
    r->dead = 1;
    close(r->fd);
    r->fd = -1;
    r->link = (WcLink){-1, NULL};
}

/* A reply that does not answer its request: the worker is killed and the instance unusable. */
static fmi2Status malformed(Remote *r, const char *fn, const char *what) {
    if (!r->dead) {
        kill(r->pid, SIGKILL);
        char why[256];
        snprintf(why, sizeof why, "sent %s and was stopped (an untrusted reply is never believed)", what);
        mark_dead(r, fn, why);
    }
    say(&r->cb, r->name, fmi2Error, "%s: %s: %s", r->name, fn, r->death);
    return fmi2Error;
}

/* One request (r->req) and its reply: the reply's reader (positioned after the status) in `rd`,
   and the status. The messages of the call are in the reply: `deliver` passes them on. */
static fmi2Status roundtrip(Remote *r, const char *fn, WcRd *rd, const unsigned char **logs, uint32_t *n_logs) {
    *n_logs = 0;
    if (r->dead) {
        say(&r->cb, r->name, fmi2Error, "%s: %s: %s; only fmi2FreeInstance is useful now", r->name, fn, r->death);
        return fmi2Error;
    }
    WcBuf *reply = &r->replies[r->depth < MAX_DEPTH ? r->depth : MAX_DEPTH];
    int limit = r->starting ? start_timeout_ms() : timeout_ms();
    int rc = wc_link_send(&r->link, &r->req);
    if (rc == 0) rc = wc_link_recv(&r->link, reply, limit, MAX_REPLY, r->req.len >= 4 ? r->req.data[0] : 0);
    if (rc == -3) return malformed(r, fn, "a reply longer than a reply can be");
    if (rc == -2) {
        kill(r->pid, SIGKILL);
        char what[160];
        snprintf(what, sizeof what, "did not answer within %g s (%s) and was stopped", limit / 1000.0,
                 r->starting ? "WAVECAT_WORKER_START_TIMEOUT, start-up" : "WAVECAT_WORKER_TIMEOUT");
        mark_dead(r, fn, what);
    } else if (rc != 0) {
        mark_dead(r, fn, "ended");
    }
    if (rc != 0) {
        say(&r->cb, r->name, fmi2Error, "%s: %s: %s", r->name, fn, r->death);
        return fmi2Error;
    }
    *rd = (WcRd){reply->data, reply->len, 0};
    *n_logs = wc_get_u32(rd);
    *logs = rd->p;
    if (*n_logs > WC_MAX_LOGS) {
        uint32_t n = *n_logs;
        *n_logs = 0;
        char what[96];
        snprintf(what, sizeof what, "a reply of %u messages (at most %u)", n, WC_MAX_LOGS);
        return malformed(r, fn, what);
    }
    for (uint32_t i = 0; i < *n_logs; ++i) {
        wc_get_i32(rd);
        wc_get_str(rd);
        wc_get_str(rd);
    }
    fmi2Status status = (fmi2Status)wc_get_i32(rd);
    if (rd->failed || status < fmi2OK || status > fmi2Pending) {
        *n_logs = 0;
        return malformed(r, fn, "a malformed reply (its messages or its status)");
    }
    return status;
}

/* Pass the call's messages to the host's logger, in order (the reply stays valid: it is this
   depth's buffer). */
static void deliver(Remote *r, const unsigned char *logs, uint32_t n_logs) {
    WcRd rd = {logs, (size_t)-1 / 2, 0};
    for (uint32_t i = 0; i < n_logs && !r->doomed; ++i) {
        fmi2Status status = (fmi2Status)wc_get_i32(&rd);
        const char *category = wc_get_str(&rd), *text = wc_get_str(&rd);
        if (!r->cb.logger || rd.failed) break;
        char *escaped = wc_escape_percent(text ? text : "");
        if (!escaped) continue;
        r->cb.logger(r->cb.componentEnvironment, r->name, status, category ? category : "", escaped);
        free(escaped);
    }
}

static void destroy(Remote *r) {
    if (!r->dead) {
        wc_buf_reset(&r->req);
        wc_put_u32(&r->req, OP_FREE);
        wc_link_send(&r->link, &r->req);
        char how[128];
        reap(r, how, sizeof how);
        close(r->fd);
    }
    close(r->out_fd);
    wc_channel_close(&r->channel);
    for (RState *s = r->states, *next; s; s = next) next = s->next, free(s);
    for (int i = 0; i <= MAX_DEPTH; ++i) {
        wc_buf_free(&r->replies[i]);
        free(r->strings[i]);
    }
    wc_buf_free(&r->req);
    free(r->name);
    free(r->guid);
    r->magic = 0;
    free(r);
}

/* ---- starting a worker ------------------------------------------------------------------------- */

static int spawn(Remote *r, const char *loader, const char *worker, char *error, size_t error_size) {
    int sv[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
        snprintf(error, error_size, "no socket for a worker process: %s", strerror(errno));
        return 0;
    }
    r->out_fd = memfd_create("wavecat-worker-output", MFD_CLOEXEC);
    int channel_fd = -1; /* no channel (the frames then go on the socket alone): the reason does not matter */
    char no_channel[256];
    const char *want = getenv("WAVECAT_WORKER_CHANNEL");
    if ((want && strcmp(want, "0") == 0) || wc_channel_create(&r->channel, &channel_fd, no_channel, sizeof no_channel))
        r->channel.base = NULL;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    if (r->out_fd >= 0) {
        posix_spawn_file_actions_adddup2(&actions, r->out_fd, 1);
        posix_spawn_file_actions_adddup2(&actions, r->out_fd, 2);
    }
    posix_spawn_file_actions_adddup2(&actions, sv[1], 3);
    if (channel_fd >= 0) posix_spawn_file_actions_adddup2(&actions, channel_fd, WC_CHANNEL_FD);
#if defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 34))
    posix_spawn_file_actions_addclosefrom_np(&actions, WC_CHANNEL_FD + 1); /* none of the host's other files */
#endif
    int direct = access(worker, X_OK) == 0; /* an extraction that kept the run bit */
    char *argv_direct[] = {(char *)worker, (char *)loader, NULL};
    char *argv_ld[] = {(char *)DYNAMIC_LOADER, (char *)worker, (char *)loader, NULL};
    int rc = posix_spawn(&r->pid, direct ? worker : DYNAMIC_LOADER, &actions, NULL, direct ? argv_direct : argv_ld,
                         environ);
    posix_spawn_file_actions_destroy(&actions);
    close(sv[1]);
    if (channel_fd >= 0) close(channel_fd); /* the mapping stays */
    r->fd = sv[0];
    r->link = (WcLink){r->fd, NULL};
    if (rc != 0) {
        snprintf(error, error_size, "the worker %s cannot be started: %s", worker, strerror(rc));
        close(r->fd);
        r->fd = -1;
        return 0;
    }
    WcBuf *hello = &r->replies[0];
    const char *problem_note = NULL;
    rc = wc_recv_max(r->fd, hello, start_timeout_ms(), WC_MAX_HELLO);
    if (rc == -3 || rc == -2) {
        kill(r->pid, SIGKILL);
        problem_note = rc == -3 ? "its first frame is longer than a hello can be" :
                                  "no hello within the start-up bound (WAVECAT_WORKER_START_TIMEOUT)";
    }
    WcRd rd = {hello->data, hello->len, 0};
    uint32_t version = rc == 0 ? wc_get_u32(&rd) : 0;
    wc_get_i32(&rd);
    const char *problem = rc == 0 ? wc_get_str(&rd) : NULL;
    int complete = rc == 0 ? wc_get_i32(&rd) : 0;
    int mapped = rc == 0 ? wc_get_i32(&rd) : 0; /* the worker maps the channel: frames cross there */
    if (rc == 0 && !rd.failed && rd.left == 0 && version == WC_WIRE_VERSION && complete && (!mapped || r->channel.base)) {
        if (mapped) r->link.channel = &r->channel;
        return 1;
    }
    if (rc == 0 && (rd.failed || rd.left || version != WC_WIRE_VERSION) && !problem_note)
        problem_note = "its first frame is not a wavecat worker's hello";
    if (rc == 0 && mapped && !r->channel.base && !problem_note)
        problem_note = "its hello says it mapped a channel it was not given";
    if (problem_note) problem = problem_note;
    if (rc == 0) kill(r->pid, SIGKILL);
    char how[128], tail[601];
    reap(r, how, sizeof how);
    last_output(r, tail, sizeof tail);
    snprintf(error, error_size, "the worker process %s did not start (%s%s%s%s%s)", worker, how,
             problem && *problem ? ": " : "", problem ? problem : "", tail[0] ? "; its output: " : "", tail);
    close(r->fd);
    r->fd = -1;
    return 0;
}

fmi2Component remote_instantiate(const char *loader, const char *worker, fmi2String name, fmi2String guid,
                                 fmi2String uri, const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                 fmi2Boolean logging, const char *why, char *error, size_t error_size) {
    Remote *r = (Remote *)calloc(1, sizeof(Remote));
    if (!r || !(r->name = strdup(name))) {
        free(r);
        snprintf(error, error_size, "out of memory");
        return NULL;
    }
    r->magic = REMOTE_MAGIC;
    r->fd = r->out_fd = -1;
    r->starting = 1;
    if (!(r->guid = strdup(guid ? guid : ""))) {
        free(r->name);
        free(r);
        snprintf(error, error_size, "out of memory");
        return NULL;
    }
    if (functions) r->cb = *functions;
    if (!spawn(r, loader, worker, error, error_size)) {
        if (r->out_fd >= 0) close(r->out_fd);
        wc_channel_close(&r->channel);
        free(r->name);
        free(r->guid);
        free(r);
        return NULL;
    }
    say(&r->cb, r->name, fmi2Warning, "%s: runs out of process (worker pid %d, %s): %s", r->name, (int)r->pid,
        r->link.channel ? "frames in shared memory" : "frames on its socket", why);
    wc_put_u32(&r->req, OP_INSTANTIATE);
    wc_put_str(&r->req, name);
    wc_put_str(&r->req, guid);
    wc_put_str(&r->req, uri);
    wc_put_i32(&r->req, visible);
    wc_put_i32(&r->req, logging);
    WcRd rd;
    const unsigned char *logs;
    uint32_t n_logs;
    fmi2Status s = roundtrip(r, "fmi2Instantiate", &rd, &logs, &n_logs);
    if (s <= fmi2Warning && (rd.failed || rd.left)) s = malformed(r, "fmi2Instantiate", "a reply with bytes left over");
    r->starting = 0;
    deliver(r, logs, n_logs);
    if (s != fmi2OK || !add_live(r)) {
        snprintf(error, error_size, "the worker could not instantiate it%s", n_logs ? " (see the messages above)" : "");
        destroy(r);
        return NULL;
    }
    return r;
}

/* ---- the calls ------------------------------------------------------------------------------------ */

/* Start a request for a live instance (NULL: not ours, or freed: fmi2Error with nothing to log). */
static Remote *begin(fmi2Component c, WcOp op) {
    if (!remote_owns(c)) return NULL;
    Remote *r = (Remote *)c;
    if (r->depth >= MAX_DEPTH) return NULL;
    ++r->depth;
    wc_buf_reset(&r->req);
    wc_put_u32(&r->req, op);
    return r;
}

/* End a call: its messages to the host, then (the outermost call) a deferred free. */
static fmi2Status end(Remote *r, fmi2Status s, const unsigned char *logs, uint32_t n_logs) {
    deliver(r, logs, n_logs);
    if (--r->depth == 0 && r->doomed) destroy(r);
    return s;
}

#define CALL(fn, op, put, take)                                                                       \
    Remote *r = begin(c, op);                                                                         \
    if (!r) return fmi2Error;                                                                         \
    put;                                                                                              \
    WcRd rd;                                                                                          \
    const unsigned char *logs;                                                                        \
    uint32_t n_logs;                                                                                  \
    fmi2Status s = roundtrip(r, #fn, &rd, &logs, &n_logs);                                            \
    if (s <= fmi2Warning) {                                                                           \
        take;                                                                                         \
        if (rd.failed || rd.left) /* short, or more than asked: not this call's reply */              \
            s = malformed(r, #fn, rd.failed ? "a reply shorter than its call's results" :             \
                                              "a reply longer than its call's results");              \
    }                                                                                                 \
    return end(r, s, logs, n_logs)

/* Refuse, before it is sent, an argument the bridge refuses in process: its message, the instance goes on. */
#define REFUSE_HERE(...)                                                                              \
    do {                                                                                              \
        say(&r->cb, r->name, fmi2Error, __VA_ARGS__);                                                 \
        return end(r, fmi2Error, NULL, 0);                                                            \
    } while (0)
#define COUNT_CHECK(fn) /* (with a NULL array the bridge says so first, as in process) */             \
    if (n > WC_MAX_VALUES && vr && v) REFUSE_HERE(WC_TOO_MANY, r->name, #fn, n, WC_MAX_VALUES)

void remote_fmi2FreeInstance(fmi2Component c) {
    if (!remote_owns(c) || !remove_live((Remote *)c)) return;
    Remote *r = (Remote *)c;
    if (r->depth > 0) r->doomed = 1; /* freed from the logger: when the outer call returns */
    else destroy(r);
}

fmi2Status remote_fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    CALL(fmi2SetDebugLogging, OP_DEBUG, {
        wc_put_i32(&r->req, on);
        wc_put_u64(&r->req, n);
        wc_put_i32(&r->req, cats == NULL);
        for (size_t i = 0; cats && i < n; ++i) wc_put_str(&r->req, cats[i] ? cats[i] : "");
    }, {});
}

fmi2Status remote_fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd,
                                      fmi2Real t1) {
    CALL(fmi2SetupExperiment, OP_SETUP, {
        wc_put_i32(&r->req, td);
        wc_put_f64(&r->req, tol);
        wc_put_f64(&r->req, t0);
        wc_put_i32(&r->req, sd);
        wc_put_f64(&r->req, t1);
    }, {});
}

#define SIMPLE(fn, op)                                                                                \
    fmi2Status remote_##fn(fmi2Component c) { CALL(fn, op, {}, {}); }
SIMPLE(fmi2EnterInitializationMode, OP_ENTER)
SIMPLE(fmi2ExitInitializationMode, OP_EXIT)
SIMPLE(fmi2Terminate, OP_TERMINATE)
SIMPLE(fmi2Reset, OP_RESET)
SIMPLE(fmi2CancelStep, OP_CANCEL)

static void put_refs(WcBuf *b, const fmi2ValueReference vr[], size_t n) {
    wc_put_u64(b, n);
    wc_put_blob(b, vr, vr ? n * sizeof *vr : 0);
}

#define GETTER(fn, op, type)                                                                          \
    fmi2Status remote_##fn(fmi2Component c, const fmi2ValueReference vr[], size_t n, type v[]) {     \
        CALL(fn, op, {                                                                                \
            COUNT_CHECK(fn);                                                                          \
            put_refs(&r->req, vr, n);                                                                 \
            wc_put_i32(&r->req, v == NULL);                                                           \
        }, {                                                                                          \
            const void *p = (v && n) ? wc_get(&rd, n * sizeof(type)) : NULL;                          \
            if (p) memcpy(v, p, n * sizeof(type));                                                    \
        });                                                                                           \
    }
GETTER(fmi2GetReal, OP_GET_REAL, fmi2Real)
GETTER(fmi2GetInteger, OP_GET_INTEGER, fmi2Integer)
GETTER(fmi2GetBoolean, OP_GET_BOOLEAN, fmi2Boolean)

fmi2Status remote_fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    CALL(fmi2GetString, OP_GET_STRING, {
        COUNT_CHECK(fmi2GetString);
        put_refs(&r->req, vr, n);
        wc_put_i32(&r->req, v == NULL);
    }, {
        for (size_t i = 0; v && i < n; ++i) { /* valid until the next call at this depth */
            v[i] = wc_get_str(&rd);
            if (!v[i]) rd.failed = 1; /* a String's value is never NULL */
        }
    });
}

#define SETTER(fn, op, type)                                                                          \
    fmi2Status remote_##fn(fmi2Component c, const fmi2ValueReference vr[], size_t n, const type v[]) { \
        CALL(fn, op, {                                                                                \
            COUNT_CHECK(fn);                                                                          \
            put_refs(&r->req, vr, n);                                                                 \
            wc_put_blob(&r->req, v, v ? n * sizeof(type) : 0);                                        \
        }, {});                                                                                       \
    }
SETTER(fmi2SetReal, OP_SET_REAL, fmi2Real)
SETTER(fmi2SetInteger, OP_SET_INTEGER, fmi2Integer)
SETTER(fmi2SetBoolean, OP_SET_BOOLEAN, fmi2Boolean)

fmi2Status remote_fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    CALL(fmi2SetString, OP_SET_STRING, {
        COUNT_CHECK(fmi2SetString);
        put_refs(&r->req, vr, n);
        wc_put_i32(&r->req, v == NULL);
        for (size_t i = 0; v && i < n; ++i) wc_put_str(&r->req, v[i]);
    }, {});
}

/* FMU states live in the worker; the host's handle is an RState holding the worker's pointer. */
static RState *find_state(Remote *r, fmi2FMUstate s) {
    for (RState *x = r->states; x; x = x->next)
        if ((void *)x == s) return x;
    return NULL;
}

static uint64_t worker_id(Remote *r, fmi2FMUstate s) {
    RState *x = find_state(r, s);
    return x ? x->id : (uint64_t)(uintptr_t)s; /* not ours: the worker refuses it (and says so) */
}

static void keep_state(Remote *r, fmi2FMUstate *state, uint64_t id, fmi2Status s) {
    if (s > fmi2Warning || !state) return;
    RState *x = find_state(r, *state);
    if (!x && (x = (RState *)calloc(1, sizeof *x))) {
        x->next = r->states;
        r->states = x;
    }
    if (x) x->id = id;
    *state = x;
}

fmi2Status remote_fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CALL(fmi2GetFMUstate, OP_GET_STATE, {
        wc_put_i32(&r->req, state == NULL);
        wc_put_u64(&r->req, state && *state ? worker_id(r, *state) : 0);
    }, { keep_state(r, state, wc_get_u64(&rd), s); });
}

fmi2Status remote_fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    CALL(fmi2SetFMUstate, OP_SET_STATE, { wc_put_u64(&r->req, worker_id(r, state)); }, {});
}

fmi2Status remote_fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CALL(fmi2FreeFMUstate, OP_FREE_STATE, { wc_put_u64(&r->req, state && *state ? worker_id(r, *state) : 0); }, {
        RState **link = &r->states;
        while (state && *link && (void *)*link != *state) link = &(*link)->next;
        if (state && *link) {
            RState *x = *link;
            *link = x->next;
            free(x);
        }
        if (state) *state = NULL;
    });
}

fmi2Status remote_fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    CALL(fmi2SerializedFMUstateSize, OP_STATE_SIZE, {
        wc_put_u64(&r->req, worker_id(r, state));
        wc_put_i32(&r->req, size == NULL);
    }, {
        uint64_t n = wc_get_u64(&rd);
        if (size) *size = (size_t)n;
    });
}

fmi2Status remote_fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    CALL(fmi2SerializeFMUstate, OP_SERIALIZE, {
        wc_put_u64(&r->req, worker_id(r, state));
        wc_put_u64(&r->req, size);
        wc_put_i32(&r->req, bytes == NULL);
    }, {
        size_t n;
        const void *p = wc_get_blob(&rd, &n);
        if (bytes && (!p || n != size)) rd.failed = 1; /* not the bytes asked for */
        else if (p && bytes) memcpy(bytes, p, n);
    });
}

fmi2Status remote_fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                          fmi2FMUstate *state) {
    CALL(fmi2DeSerializeFMUstate, OP_DESERIALIZE, {
        /* the bridge's checks of the bytes, here: a size past the bytes would be read before it is sent */
        if (!state || (!bytes && size > 0))
            REFUSE_HERE("%s: fmi2DeSerializeFMUstate: a NULL pointer for the bytes or the state", r->name);
        WcStateHeader h;
        size_t offset;
        char why[512];
        if (wc_header_read((const unsigned char *)bytes, size, r->guid, &h, &offset, why, sizeof why))
            REFUSE_HERE("%s: fmi2DeSerializeFMUstate: %s", r->name, why);
        wc_put_blob(&r->req, bytes, bytes ? size : 0);
        wc_put_u64(&r->req, size);
        wc_put_i32(&r->req, state == NULL);
    }, {
        uint64_t id = wc_get_u64(&rd);
        if (state) *state = NULL; /* a new state, never an existing one */
        keep_state(r, state, id, s);
    });
}

/* The derivative functions: the bridge says they are not supported (the arguments do not matter). */
fmi2Status remote_fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vu[], size_t nu,
                                               const fmi2ValueReference vk[], size_t nk, const fmi2Real dk[],
                                               fmi2Real du[]) {
    (void)vu, (void)nu, (void)vk, (void)nk, (void)dk, (void)du;
    CALL(fmi2GetDirectionalDerivative, OP_UNSUPPORTED, { wc_put_i32(&r->req, 0); }, {});
}

fmi2Status remote_fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                              const fmi2Integer o[], const fmi2Real v[]) {
    (void)vr, (void)n, (void)o, (void)v;
    CALL(fmi2SetRealInputDerivatives, OP_UNSUPPORTED, { wc_put_i32(&r->req, 1); }, {});
}

fmi2Status remote_fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                               const fmi2Integer o[], fmi2Real v[]) {
    (void)vr, (void)n, (void)o, (void)v;
    CALL(fmi2GetRealOutputDerivatives, OP_UNSUPPORTED, { wc_put_i32(&r->req, 2); }, {});
}

fmi2Status remote_fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean ns) {
    CALL(fmi2DoStep, OP_DO_STEP, {
        wc_put_f64(&r->req, t);
        wc_put_f64(&r->req, h);
        wc_put_i32(&r->req, ns);
    }, {});
}

#define STATUS(fn, letter, type, field)                                                               \
    fmi2Status remote_##fn(fmi2Component c, const fmi2StatusKind k, type *v) {                        \
        CALL(fn, OP_STATUS, {                                                                         \
            wc_put_i32(&r->req, letter);                                                              \
            wc_put_i32(&r->req, (int32_t)k);                                                          \
            wc_put_i32(&r->req, v == NULL);                                                           \
        }, {                                                                                          \
            fmi2Status vs = (fmi2Status)wc_get_i32(&rd);                                              \
            fmi2Real vr = wc_get_f64(&rd);                                                            \
            fmi2Integer vi = wc_get_i32(&rd);                                                         \
            fmi2Boolean vb = wc_get_i32(&rd);                                                         \
            fmi2String vstr = wc_get_str(&rd);                                                        \
            (void)vs;                                                                                 \
            (void)vr;                                                                                 \
            (void)vi;                                                                                 \
            (void)vb;                                                                                 \
            (void)vstr;                                                                               \
            if (v && s == fmi2OK) *v = field;                                                         \
        });                                                                                           \
    }
STATUS(fmi2GetStatus, 'S', fmi2Status, vs)
STATUS(fmi2GetRealStatus, 'R', fmi2Real, vr)
STATUS(fmi2GetIntegerStatus, 'I', fmi2Integer, vi)
STATUS(fmi2GetBooleanStatus, 'B', fmi2Boolean, vb)
STATUS(fmi2GetStringStatus, 'T', fmi2String, vstr)
