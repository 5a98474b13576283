/*
 * A minimal FMI 2.0 Co-Simulation host in C for the tests: no Python in the process.
 *
 *   fmi2_host BINARY.so < script
 *   fmi2_host BINARY.so --serve < trials
 *
 * It dlopens the FMU's binary and runs the commands of the script, one per line, printing one
 * line per call: "<command> <status>" (status as the number fmi2Status gives, or "null"/"ptr" for
 * fmi2Instantiate) and the values a getter returns. The logger prints "LOG <status> <category>
 * <message>" to stdout, formatting the message as the standard says (a printf format).
 *
 * Commands (VR: value reference; T: time; values as C parses them, "nan" and "inf" included):
 *   instantiate NAME TYPE GUID URI LOGGING     TYPE 0 = Model Exchange, 1 = Co-Simulation;
 *                                              "-" for NAME, GUID or URI passes NULL
 *   setup TOLDEF TOL START STOPDEF STOP        fmi2SetupExperiment
 *   enter | exit | terminate | reset | free    the calls of those names
 *   freekeep                                   fmi2FreeInstance, keeping the (now stale) handle
 *   setreal VR X [VR X ...]   setint VR N ...  setbool VR B ...   setstring VR HEX ...
 *   getreal VR ...            getint VR ...    getbool VR ...     getstring VR ...
 *   dostep T H [NOSETPRIOR]
 *   getstate SLOT | setstate SLOT | freestate SLOT      FMU states in slots 0..7
 *   serialize SLOT | deserialize SLOT                   through one byte buffer
 *   deserializesize SLOT SIZE                         the buffer passed with another size (a host's mistake)
 *   getrealmany N [VR,VR,...]                           one fmi2GetReal naming N values (the references in
 *                                                       turn; default 0); fmi2OK: a line "values SUM", SUM
 *                                                       the sum of (i + 1) v[i] (the values in their order)
 *   patch OFFSET HEX                                    overwrite bytes of that buffer (a corrupted state)
 *   status KIND                                         fmi2GetRealStatus / fmi2GetBooleanStatus
 *   run START STOP H VR,VR,... FILE            doStep from START to STOP with step H (integer step
 *                                              counter), writing time and the Reals to a CSV FILE
 *   debug ON                                   fmi2SetDebugLogging(ON, 0, NULL)
 *   rss                                        this process's resident memory in kB
 *   clock                                      monotonic seconds (time the calls between two clocks)
 *   cycles N GUID URI H                        N times: instantiate, initialize, 100 steps of H, free
 *   # comment
 *
 * --serve (the fuzz tests): the first block, up to a line "run", runs in this process (a warm-up
 * that loads the runtime); every later block runs in a child forked for it, so that a crash ends
 * only that trial. After each block the host prints "trial-exit CODE SIGNAL" and "ready".
 */
#include <sys/wait.h>
#include <unistd.h>
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

typedef fmi2Component (*instantiate_t)(fmi2String, fmi2Type, fmi2String, fmi2String, const fmi2CallbackFunctions *,
                                       fmi2Boolean, fmi2Boolean);
typedef void (*free_t)(fmi2Component);
typedef fmi2Status (*simple_t)(fmi2Component);
typedef fmi2Status (*setup_t)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
typedef fmi2Status (*getreal_t)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
typedef fmi2Status (*getint_t)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]);
typedef fmi2Status (*getstr_t)(fmi2Component, const fmi2ValueReference[], size_t, fmi2String[]);
typedef fmi2Status (*setreal_t)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
typedef fmi2Status (*setint_t)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[]);
typedef fmi2Status (*setstr_t)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2String[]);
typedef fmi2Status (*dostep_t)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef fmi2Status (*getstate_t)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*setstate_t)(fmi2Component, fmi2FMUstate);
typedef fmi2Status (*sersize_t)(fmi2Component, fmi2FMUstate, size_t *);
typedef fmi2Status (*ser_t)(fmi2Component, fmi2FMUstate, fmi2Byte[], size_t);
typedef fmi2Status (*deser_t)(fmi2Component, const fmi2Byte[], size_t, fmi2FMUstate *);
typedef fmi2Status (*realstatus_t)(fmi2Component, const fmi2StatusKind, fmi2Real *);
typedef fmi2Status (*boolstatus_t)(fmi2Component, const fmi2StatusKind, fmi2Boolean *);
typedef fmi2Status (*debug_t)(fmi2Component, fmi2Boolean, size_t, const fmi2String[]);

static void *lib;
static void *sym(const char *name) {
    void *p = dlsym(lib, name);
    if (!p) {
        printf("missing %s\n", name);
        exit(3);
    }
    return p;
}

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env, (void)name;
    char text[8192];
    va_list ap;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message ? message : "", ap);
    va_end(ap);
    for (char *p = text; *p; ++p)
        if (*p == '\n') *p = ' ';
    printf("LOG %d %s %s\n", (int)status, category ? category : "", text);
    fflush(stdout);
}

static const char *arg(char **save) { return strtok_r(NULL, " \t\n", save); }
static const char *nullable(const char *s) { return (s && strcmp(s, "-") == 0) ? NULL : s; }

static size_t parse_hex(const char *hex, char *out, size_t size) {
    size_t n = 0;
    if (strcmp(hex, "-") == 0) return 0;
    for (const char *p = hex; p[0] && p[1] && n + 1 < size; p += 2) {
        unsigned int b;
        sscanf(p, "%2x", &b);
        out[n++] = (char)b;
    }
    out[n] = '\0';
    return n;
}

static fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
static fmi2Component c = NULL;
static fmi2FMUstate slots[8] = {0};
static char *buffer = NULL;
static size_t buffer_size = 0;

/* Run one command line. */
static int command(char *line) {
    {
        char *save = NULL;
        const char *cmd = strtok_r(line, " \t\n", &save);
        if (!cmd || cmd[0] == '#') return 0;
        if (strcmp(cmd, "clock") == 0) { /* monotonic seconds, for timing the calls between two clocks */
            struct timespec ts;
            clock_gettime(CLOCK_MONOTONIC, &ts);
            printf("clock %.6f\n", (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec);
            return 0;
        }
        if (strcmp(cmd, "instantiate") == 0) {
            const char *name = nullable(arg(&save));
            int type = atoi(arg(&save));
            const char *guid = nullable(arg(&save));
            const char *uri = nullable(arg(&save));
            int logging = atoi(arg(&save));
            c = ((instantiate_t)sym("fmi2Instantiate"))(name, (fmi2Type)type, guid, uri, &cb, fmi2False, logging);
            printf("instantiate %s\n", c ? "ptr" : "null");
        } else if (strcmp(cmd, "free") == 0 || strcmp(cmd, "freekeep") == 0) {
            ((free_t)sym("fmi2FreeInstance"))(c);
            if (strcmp(cmd, "free") == 0) c = NULL; /* freekeep: a careless host keeps the stale handle */
            printf("%s done\n", cmd);
        } else if (strcmp(cmd, "setup") == 0) {
            int td = atoi(arg(&save));
            double tol = strtod(arg(&save), NULL), t0 = strtod(arg(&save), NULL);
            int sd = atoi(arg(&save));
            double t1 = strtod(arg(&save), NULL);
            printf("setup %d\n", ((setup_t)sym("fmi2SetupExperiment"))(c, td, tol, t0, sd, t1));
        } else if (!strcmp(cmd, "enter") || !strcmp(cmd, "exit") || !strcmp(cmd, "terminate") ||
                   !strcmp(cmd, "reset")) {
            const char *fn = !strcmp(cmd, "enter")   ? "fmi2EnterInitializationMode"
                             : !strcmp(cmd, "exit")  ? "fmi2ExitInitializationMode"
                             : !strcmp(cmd, "reset") ? "fmi2Reset"
                                                     : "fmi2Terminate";
            printf("%s %d\n", cmd, ((simple_t)sym(fn))(c));
        } else if (!strcmp(cmd, "setreal") || !strcmp(cmd, "setint") || !strcmp(cmd, "setbool") ||
                   !strcmp(cmd, "setstring")) {
            fmi2ValueReference vr[64];
            double reals[64];
            int ints[64];
            static char strings[64][4096];
            fmi2String sv[64];
            size_t n = 0;
            const char *a;
            while (n < 64 && (a = arg(&save))) {
                vr[n] = (fmi2ValueReference)strtoul(a, NULL, 10);
                const char *v = arg(&save);
                if (!v) break;
                reals[n] = strtod(v, NULL);
                ints[n] = (int)strtoll(v, NULL, 10);
                parse_hex(v, strings[n], sizeof strings[n]);
                sv[n] = strcmp(v, "-") == 0 ? NULL : strings[n];
                ++n;
            }
            fmi2Status s;
            if (!strcmp(cmd, "setreal")) s = ((setreal_t)sym("fmi2SetReal"))(c, vr, n, reals);
            else if (!strcmp(cmd, "setint")) s = ((setint_t)sym("fmi2SetInteger"))(c, vr, n, ints);
            else if (!strcmp(cmd, "setbool")) s = ((setint_t)sym("fmi2SetBoolean"))(c, vr, n, ints);
            else s = ((setstr_t)sym("fmi2SetString"))(c, vr, n, sv);
            printf("%s %d\n", cmd, s);
        } else if (!strcmp(cmd, "getreal") || !strcmp(cmd, "getint") || !strcmp(cmd, "getbool") ||
                   !strcmp(cmd, "getstring")) {
            fmi2ValueReference vr[64];
            size_t n = 0;
            const char *a;
            while (n < 64 && (a = arg(&save))) vr[n++] = (fmi2ValueReference)strtoul(a, NULL, 10);
            double reals[64];
            int ints[64];
            fmi2String sv[64];
            fmi2Status s;
            char text[8192] = "";
            size_t used = 0;
            if (!strcmp(cmd, "getreal")) {
                s = ((getreal_t)sym("fmi2GetReal"))(c, vr, n, reals);
                for (size_t i = 0; s <= fmi2Warning && i < n; ++i)
                    used += snprintf(text + used, sizeof text - used, " %.17g", reals[i]);
            } else if (!strcmp(cmd, "getstring")) {
                s = ((getstr_t)sym("fmi2GetString"))(c, vr, n, sv);
                for (size_t i = 0; s <= fmi2Warning && i < n && used < sizeof text - 100; ++i)
                    used += snprintf(text + used, sizeof text - used, " %.60s", sv[i]);
            } else {
                s = ((getint_t)sym(!strcmp(cmd, "getint") ? "fmi2GetInteger" : "fmi2GetBoolean"))(c, vr, n, ints);
                for (size_t i = 0; s <= fmi2Warning && i < n; ++i)
                    used += snprintf(text + used, sizeof text - used, " %d", ints[i]);
            }
            printf("%s %d%s", cmd, s, text);
            printf("\n");
        } else if (strcmp(cmd, "dostep") == 0) {
            double t = strtod(arg(&save), NULL), h = strtod(arg(&save), NULL);
            const char *ns = arg(&save);
            printf("dostep %d\n", ((dostep_t)sym("fmi2DoStep"))(c, t, h, ns ? atoi(ns) : fmi2True));
        } else if (strcmp(cmd, "getstate") == 0) {
            int k = atoi(arg(&save)) & 7;
            printf("getstate %d\n", ((getstate_t)sym("fmi2GetFMUstate"))(c, &slots[k]));
        } else if (strcmp(cmd, "setstate") == 0) {
            int k = atoi(arg(&save)) & 7;
            printf("setstate %d\n", ((setstate_t)sym("fmi2SetFMUstate"))(c, slots[k]));
        } else if (strcmp(cmd, "freestate") == 0) {
            int k = atoi(arg(&save)) & 7;
            fmi2Status s = ((getstate_t)sym("fmi2FreeFMUstate"))(c, &slots[k]);
            printf("freestate %d %s\n", s, slots[k] ? "set" : "null");
        } else if (strcmp(cmd, "serialize") == 0) {
            int k = atoi(arg(&save)) & 7;
            size_t size = 0;
            fmi2Status s = ((sersize_t)sym("fmi2SerializedFMUstateSize"))(c, slots[k], &size);
            if (s == fmi2OK) {
                free(buffer);
                buffer = (char *)malloc(size ? size : 1);
                buffer_size = size;
                s = ((ser_t)sym("fmi2SerializeFMUstate"))(c, slots[k], buffer, size);
            }
            printf("serialize %d %zu\n", s, buffer_size);
        } else if (strcmp(cmd, "deserialize") == 0) {
            int k = atoi(arg(&save)) & 7;
            printf("deserialize %d\n", ((deser_t)sym("fmi2DeSerializeFMUstate"))(c, buffer, buffer_size, &slots[k]));
        } else if (strcmp(cmd, "getrealmany") == 0) { /* one call naming N values (value reference 0 each) */
            size_t n = (size_t)strtoull(arg(&save), NULL, 10);
            fmi2ValueReference *vrs = calloc(n ? n : 1, sizeof *vrs);
            fmi2Real *vals = calloc(n ? n : 1, sizeof *vals);
            const char *list = arg(&save);
            fmi2ValueReference cycle[64];
            size_t k = 0;
            for (char *end; list && *list && k < 64; list = *end == ',' ? end + 1 : end) {
                cycle[k++] = (fmi2ValueReference)strtoul(list, &end, 10);
                if (end == list) break;
            }
            for (size_t i = 0; vrs && k && i < n; ++i) vrs[i] = cycle[i % k];
            typedef fmi2Status (*get_real_t)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
            int st = vrs && vals ? (int)((get_real_t)sym("fmi2GetReal"))(c, vrs, n, vals) : -1;
            printf("getrealmany %d\n", st);
            double sum = 0.0;
            for (size_t i = 0; st == 0 && i < n; ++i) sum += (double)(i + 1) * vals[i];
            if (st == 0) printf("values %.17g\n", sum);
            free(vrs);
            free(vals);
        } else if (strcmp(cmd, "deserializesize") == 0) { /* the buffer with another size: a host's mistake */
            int k = atoi(arg(&save)) & 7;
            size_t size = (size_t)strtoull(arg(&save), NULL, 10);
            printf("deserializesize %d\n", ((deser_t)sym("fmi2DeSerializeFMUstate"))(c, buffer, size, &slots[k]));
        } else if (strcmp(cmd, "patch") == 0) {
            size_t offset = strtoul(arg(&save), NULL, 10);
            char bytes[256];
            size_t n = parse_hex(arg(&save), bytes, sizeof bytes);
            for (size_t i = 0; i < n && offset + i < buffer_size; ++i) buffer[offset + i] = bytes[i];
            printf("patch %zu\n", n);
        } else if (strcmp(cmd, "status") == 0) {
            int kind = atoi(arg(&save));
            if (kind == fmi2Terminated) {
                fmi2Boolean b = 0;
                fmi2Status s = ((boolstatus_t)sym("fmi2GetBooleanStatus"))(c, fmi2Terminated, &b);
                printf("status %d %d\n", s, b);
            } else {
                fmi2Real r = 0;
                fmi2Status s = ((realstatus_t)sym("fmi2GetRealStatus"))(c, (fmi2StatusKind)kind, &r);
                printf("status %d %.17g\n", s, r);
            }
        } else if (strcmp(cmd, "rss") == 0) {
            FILE *f = fopen("/proc/self/status", "r");
            char l[256];
            long kb = -1;
            while (f && fgets(l, sizeof l, f))
                if (strncmp(l, "VmRSS:", 6) == 0) kb = atol(l + 6);
            if (f) fclose(f);
            printf("rss %ld\n", kb);
        } else if (strcmp(cmd, "cycles") == 0) {
            long n = atol(arg(&save));
            const char *guid = arg(&save), *uri = arg(&save);
            double h = strtod(arg(&save), NULL);
            int bad = 0;
            for (long i = 0; i < n; ++i) {
                fmi2Component x = ((instantiate_t)sym("fmi2Instantiate"))("cycle", fmi2CoSimulation, guid, uri, &cb,
                                                                           fmi2False, fmi2False);
                if (!x) {
                    ++bad;
                    continue;
                }
                bad += ((setup_t)sym("fmi2SetupExperiment"))(x, 0, 0.0, 0.0, 0, 0.0) != fmi2OK;
                bad += ((simple_t)sym("fmi2EnterInitializationMode"))(x) != fmi2OK;
                bad += ((simple_t)sym("fmi2ExitInitializationMode"))(x) != fmi2OK;
                for (int k = 0; k < 100; ++k) bad += ((dostep_t)sym("fmi2DoStep"))(x, k * h, h, fmi2True) != fmi2OK;
                ((simple_t)sym("fmi2Terminate"))(x);
                ((free_t)sym("fmi2FreeInstance"))(x);
            }
            printf("cycles %d\n", bad);
        } else if (strcmp(cmd, "debug") == 0) {
            int on = atoi(arg(&save));
            printf("debug %d\n", ((debug_t)sym("fmi2SetDebugLogging"))(c, on, 0, NULL));
        } else if (strcmp(cmd, "run") == 0) {
            double t0 = strtod(arg(&save), NULL), t1 = strtod(arg(&save), NULL), h = strtod(arg(&save), NULL);
            char *list = strdup(arg(&save));
            const char *file = arg(&save);
            fmi2ValueReference vr[64];
            size_t n = 0;
            for (char *s2 = NULL, *tok = strtok_r(list, ",", &s2); tok && n < 64; tok = strtok_r(NULL, ",", &s2))
                vr[n++] = (fmi2ValueReference)strtoul(tok, NULL, 10);
            free(list);
            FILE *out = fopen(file, "w");
            if (!out) {
                printf("run cannot write %s\n", file);
                return 0;
            }
            getreal_t get = (getreal_t)sym("fmi2GetReal");
            dostep_t step = (dostep_t)sym("fmi2DoStep");
            double values[64];
            long steps = (long)((t1 - t0) / h + 0.5);
            fmi2Status s = get(c, vr, n, values);
            for (long k = 0; s <= fmi2Warning; ++k) {
                double t = t0 + k * h;
                fprintf(out, "%.17g", t);
                for (size_t i = 0; i < n; ++i) fprintf(out, ",%.17g", values[i]);
                fprintf(out, "\n");
                if (k == steps) break;
                s = step(c, t, h, fmi2True);
                if (s <= fmi2Warning) s = get(c, vr, n, values);
            }
            fclose(out);
            printf("run %d\n", s);
        } else {
            printf("unknown command %s\n", cmd);
        }
    }
    return 0;
}

int main(int argc, char **argv) {
    if (argc < 2 || (argc == 3 && strcmp(argv[2], "--serve") != 0) || argc > 3) {
        fprintf(stderr, "usage: fmi2_host BINARY.so [--serve] < script\n");
        return 2;
    }
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        printf("dlopen failed: %s\n", dlerror());
        return 3;
    }
    setvbuf(stdout, NULL, _IOLBF, 0);
    static char line[65536];
    if (argc == 2) {
        while (fgets(line, sizeof line, stdin)) command(line);
        free(buffer);
        printf("end\n");
        return 0;
    }
    /* --serve: read a block up to "run"; the first runs here (warm-up), each later one in a child */
    static char block[1 << 20];
    for (int warm = 1;; warm = 0) {
        size_t used = 0;
        int complete = 0;
        while (fgets(line, sizeof line, stdin)) {
            const char *t = line + strspn(line, " \t");
            if (strncmp(t, "run", 3) == 0 && strspn(t + 3, " \t\r\n") == strlen(t + 3)) {
                complete = 1;
                break;
            }
            size_t n = strlen(line);
            if (used + n + 1 < sizeof block) {
                memcpy(block + used, line, n);
                used += n;
            }
        }
        block[used] = '\0';
        if (!complete && used == 0) return 0;
        pid_t pid = warm ? 0 : fork();
        if (pid < 0) return 4;
        if (pid == 0) {
            for (char *save = NULL, *l = strtok_r(block, "\n", &save); l; l = strtok_r(NULL, "\n", &save)) {
                char copy[65536];
                snprintf(copy, sizeof copy, "%s\n", l);
                command(copy);
            }
            printf("end\n");
            fflush(stdout);
            if (!warm) _exit(0);
            c = NULL;
            printf("trial-exit 0 0\nready\n");
            fflush(stdout);
        } else {
            int status = 0;
            waitpid(pid, &status, 0);
            printf("trial-exit %d %d\nready\n", WIFEXITED(status) ? WEXITSTATUS(status) : -1,
                   WIFSIGNALED(status) ? WTERMSIG(status) : 0);
            fflush(stdout);
        }
        if (!complete) return 0;
    }
}
