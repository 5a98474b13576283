/*
 * A hostile FMI 2.0 host in C for the tests (no Python in the process): threads and re-entrant loggers.
 *
 *   fmi2_stress threads ROUNDS H FMU [FMU ...]      FMU: BINARY.so,GUID,FOLDER (the extracted FMU)
 *       ROUNDS times, in a new child process each (so that each round is the process's first
 *       instantiation): dlopen every binary, then one thread per FMU, released together, each
 *       instantiates, initializes, makes 10 steps of H, reads value reference 0 if it is Real,
 *       terminates and frees. Prints "round K exit CODE SIGNAL" (exit 0: every call fmi2OK) and
 *       "threads ROUNDS OK FAILED CRASHED".
 *   fmi2_stress reentrant DEPTH H FMU
 *       A logger that calls the same instance again while it forwards a message: fmi2GetReal of an
 *       unknown value reference and fmi2DoStep with h = -1, nested up to DEPTH levels, while an outer
 *       fmi2DoStep(h = -1) and then an outer fmi2GetReal of an unknown value reference hand over
 *       their messages. Prints one line per nested call ("nested LEVEL getreal STATUS dostep
 *       STATUS") and, between the two, that the instance still steps ("after dostep STATUS").
 *   fmi2_stress freeinlogger H FMU
 *       A logger that frees the instance while a call on it forwards a message (then the call
 *       returns and later calls on the stale handle return fmi2Error).
 *   fmi2_stress worker kill|stop H FMU      (WAVECAT_PROCESS=out)
 *       Steps the instance, then kills its worker process (SIGKILL), or stops it (SIGSTOP: a hang;
 *       WAVECAT_WORKER_TIMEOUT=1 from then on), and steps again: prints each status, and "end".
 *   fmi2_stress many N CYCLES H FMU
 *       N instances alive at once (each initialized and stepped), then CYCLES instantiate /
 *       initialize / step / free cycles: prints "alive N BAD", the resident memory before and
 *       after the cycles ("rss KB KB") and "end".
 */
#include <dlfcn.h>
#include <signal.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fmi2Functions.h"

typedef struct {
    char binary[4096], guid[256], uri[4200];
    void *lib;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2DoStepTYPE *do_step;
    fmi2GetRealTYPE *get_real;
    fmi2TerminateTYPE *terminate;
    int failed;
} Fmu;

static double step_size = 0.01;
static pthread_barrier_t barrier;

static void quiet_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                         fmi2String message, ...) {
    (void)env, (void)category;
    if (status >= fmi2Warning) printf("LOG %s %d %s\n", name ? name : "", (int)status, message ? message : "");
}

static int parse(const char *spec, Fmu *f) {
    const char *a = strchr(spec, ','), *b = a ? strchr(a + 1, ',') : NULL;
    if (!a || !b) return 0;
    snprintf(f->binary, sizeof f->binary, "%.*s", (int)(a - spec), spec);
    snprintf(f->guid, sizeof f->guid, "%.*s", (int)(b - a - 1), a + 1);
    snprintf(f->uri, sizeof f->uri, "file://%s/resources", b + 1);
    return 1;
}

static int load(Fmu *f) {
    f->lib = dlopen(f->binary, RTLD_NOW | RTLD_LOCAL);
    if (!f->lib) {
        printf("dlopen %s: %s\n", f->binary, dlerror());
        return 0;
    }
#define SYM(field, name) f->field = (void *)dlsym(f->lib, name)
    SYM(instantiate, "fmi2Instantiate");
    SYM(free_instance, "fmi2FreeInstance");
    SYM(setup, "fmi2SetupExperiment");
    SYM(enter, "fmi2EnterInitializationMode");
    SYM(exit_init, "fmi2ExitInitializationMode");
    SYM(do_step, "fmi2DoStep");
    SYM(get_real, "fmi2GetReal");
    SYM(terminate, "fmi2Terminate");
#undef SYM
    return f->instantiate && f->free_instance && f->setup && f->enter && f->exit_init && f->do_step && f->get_real &&
           f->terminate;
}

static void *life(void *arg) {
    Fmu *f = (Fmu *)arg;
    static const fmi2CallbackFunctions cb = {quiet_logger, calloc, free, NULL, NULL};
    char name[64];
    snprintf(name, sizeof name, "thread-%p", arg);
    pthread_barrier_wait(&barrier);
    fmi2Component c = f->instantiate(name, fmi2CoSimulation, f->guid, f->uri, &cb, fmi2False, fmi2False);
    if (!c) {
        printf("%s: instantiate returned NULL\n", f->binary);
        f->failed = 1;
        return NULL;
    }
    int bad = f->setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK;
    bad += f->enter(c) != fmi2OK;
    bad += f->exit_init(c) != fmi2OK;
    for (int k = 0; k < 10; ++k) bad += f->do_step(c, k * step_size, step_size, fmi2True) > fmi2Warning;
    bad += f->terminate(c) != fmi2OK;
    f->free_instance(c);
    if (bad) printf("%s: %d calls failed\n", f->binary, bad);
    f->failed = bad != 0;
    return NULL;
}

static int round_in_child(Fmu *fmus, int n) {
    for (int i = 0; i < n; ++i)
        if (!load(&fmus[i])) return 3;
    pthread_t *threads = calloc((size_t)n, sizeof *threads);
    pthread_barrier_init(&barrier, NULL, (unsigned)n);
    for (int i = 0; i < n; ++i) pthread_create(&threads[i], NULL, life, &fmus[i]);
    int failed = 0;
    for (int i = 0; i < n; ++i) {
        pthread_join(threads[i], NULL);
        failed += fmus[i].failed;
    }
    free(threads);
    fflush(stdout);
    return failed ? 1 : 0;
}

static int threads_mode(int rounds, Fmu *fmus, int n) {
    int ok = 0, failed = 0, crashed = 0;
    for (int r = 0; r < rounds; ++r) {
        fflush(stdout);
        pid_t pid = fork();
        if (pid == 0) _exit(round_in_child(fmus, n));
        int status = 0;
        waitpid(pid, &status, 0);
        int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1, sig = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
        printf("round %d exit %d %d\n", r, code, sig);
        if (sig) ++crashed;
        else if (code) ++failed;
        else ++ok;
    }
    printf("threads %d %d %d %d\n", rounds, ok, failed, crashed);
    return 0;
}

/* ---- re-entrant loggers ------------------------------------------------------------------------- */

static Fmu target;
static fmi2Component instance;
static int max_depth, depth, free_in_logger;
static double now;

static void reentrant_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                             fmi2String message, ...) {
    (void)env, (void)name, (void)category;
    printf("LOG %d %d %.200s\n", depth, (int)status, message ? message : "");
    if (free_in_logger) {
        if (free_in_logger == 1) {
            free_in_logger = 2;
            target.free_instance(instance);
            printf("freed in the logger\n");
        }
        return;
    }
    if (depth >= max_depth) return;
    ++depth;
    const fmi2ValueReference unknown = 987654321u;
    fmi2Real x = 0.0;
    fmi2Status g = target.get_real(instance, &unknown, 1, &x);
    fmi2Status s = target.do_step(instance, now, -1.0, fmi2True);
    printf("nested %d getreal %d dostep %d\n", depth, (int)g, (int)s);
    --depth;
}

static int reentrant_mode(int free_mode) {
    static const fmi2CallbackFunctions cb = {reentrant_logger, calloc, free, NULL, NULL};
    if (!load(&target)) return 3;
    instance = target.instantiate("reentrant", fmi2CoSimulation, target.guid, target.uri, &cb, fmi2False, fmi2True);
    if (!instance) {
        printf("instantiate returned NULL\n");
        return 1;
    }
    printf("setup %d\n", target.setup(instance, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    printf("enter %d\n", target.enter(instance));
    printf("exit %d\n", target.exit_init(instance));
    printf("step %d\n", target.do_step(instance, 0.0, step_size, fmi2True));
    now = step_size;
    free_in_logger = free_mode;
    const fmi2ValueReference unknown = 987654321u;
    fmi2Real x = 0.0;
    if (free_mode) {
        printf("outer getreal %d\n", target.get_real(instance, &unknown, 1, &x));
        printf("after getreal %d\n", target.get_real(instance, &unknown, 1, &x));
        printf("after dostep %d\n", target.do_step(instance, now, step_size, fmi2True));
        target.free_instance(instance); /* a stale handle: nothing happens */
        printf("end\n");
        return 0;
    }
    printf("outer dostep %d\n", target.do_step(instance, now, -1.0, fmi2True));
    int saved = max_depth;
    max_depth = 0;
    printf("after dostep %d\n", target.do_step(instance, now, step_size, fmi2True)); /* the instance is intact */
    now += step_size;
    max_depth = saved;
    printf("outer getreal %d\n", target.get_real(instance, &unknown, 1, &x));
    max_depth = 0;
    printf("terminate %d\n", target.terminate(instance));
    target.free_instance(instance);
    printf("end\n");
    return 0;
}

/* ---- out of process: the worker killed, stopped; many instances --------------------------------------- */

static int worker_pid;

static void pid_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                       fmi2String message, ...) {
    (void)env, (void)name, (void)category;
    const char *p = message ? strstr(message, "worker pid ") : NULL;
    if (p) worker_pid = atoi(p + 11);
    printf("LOG %d %.600s\n", (int)status, message ? message : "");
}

static int worker_mode(const char *how) {
    static const fmi2CallbackFunctions cb = {pid_logger, calloc, free, NULL, NULL};
    if (!load(&target)) return 3;
    instance = target.instantiate("remote", fmi2CoSimulation, target.guid, target.uri, &cb, fmi2False, fmi2False);
    printf("instantiate %s worker %d\n", instance ? "ptr" : "null", worker_pid);
    if (!instance || worker_pid <= 0) return 1;
    target.setup(instance, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    target.enter(instance);
    printf("exit %d\n", target.exit_init(instance));
    printf("step %d\n", target.do_step(instance, 0.0, step_size, fmi2True));
    if (strcmp(how, "stop") == 0) setenv("WAVECAT_WORKER_TIMEOUT", "1", 1); /* read at each call */
    kill(worker_pid, strcmp(how, "kill") == 0 ? SIGKILL : SIGSTOP);
    printf("step %d\n", target.do_step(instance, step_size, step_size, fmi2True));
    printf("step %d\n", target.do_step(instance, step_size, step_size, fmi2True));
    const fmi2ValueReference vr = 0;
    fmi2Real x;
    printf("getreal %d\n", target.get_real(instance, &vr, 1, &x));
    target.free_instance(instance);
    printf("gone %d\n", kill(worker_pid, 0) != 0);
    printf("end\n");
    return 0;
}

static long rss_kb(void) {
    FILE *f = fopen("/proc/self/status", "r");
    char line[256];
    long kb = -1;
    while (f && fgets(line, sizeof line, f))
        if (strncmp(line, "VmRSS:", 6) == 0) kb = atol(line + 6);
    if (f) fclose(f);
    return kb;
}

static int life_of(fmi2Component *out, int steps) {
    static const fmi2CallbackFunctions cb = {quiet_logger, calloc, free, NULL, NULL};
    fmi2Component c = target.instantiate("many", fmi2CoSimulation, target.guid, target.uri, &cb, fmi2False, fmi2False);
    if (!c) return 1;
    int bad = target.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK;
    bad += target.enter(c) != fmi2OK;
    bad += target.exit_init(c) != fmi2OK;
    for (int k = 0; k < steps; ++k) bad += target.do_step(c, k * step_size, step_size, fmi2True) > fmi2Warning;
    if (out) *out = c;
    else target.free_instance(c);
    return bad;
}

static int many_mode(int n, int cycles) {
    if (!load(&target)) return 3;
    fmi2Component *all = calloc((size_t)n, sizeof *all);
    int bad = 0;
    for (int i = 0; i < n; ++i) bad += life_of(&all[i], 10);
    for (int i = 0; i < n; ++i) bad += all[i] ? target.do_step(all[i], 10 * step_size, step_size, fmi2True) > 1 : 1;
    printf("alive %d %d\n", n, bad);
    for (int i = 0; i < n; ++i)
        if (all[i]) target.free_instance(all[i]);
    free(all);
    int warm = cycles / 10 > 0 ? cycles / 10 : 1;
    for (int i = 0; i < warm; ++i) bad += life_of(NULL, 10); /* allocators settle */
    long before = rss_kb();
    for (int i = 0; i < cycles; ++i) bad += life_of(NULL, 10);
    printf("rss %ld %ld\ncycles %d %d\nend\n", before, rss_kb(), cycles, bad);
    return 0;
}

int main(int argc, char **argv) {
    setvbuf(stdout, NULL, _IOLBF, 0);
    if (argc >= 5 && strcmp(argv[1], "threads") == 0) {
        int n = argc - 4;
        Fmu *fmus = calloc((size_t)n, sizeof *fmus);
        step_size = strtod(argv[3], NULL);
        for (int i = 0; i < n; ++i)
            if (!parse(argv[4 + i], &fmus[i])) return 2;
        int rc = threads_mode(atoi(argv[2]), fmus, n);
        free(fmus);
        return rc;
    }
    if (argc == 5 && strcmp(argv[1], "reentrant") == 0) {
        max_depth = atoi(argv[2]);
        step_size = strtod(argv[3], NULL);
        return parse(argv[4], &target) ? reentrant_mode(0) : 2;
    }
    if (argc == 4 && strcmp(argv[1], "freeinlogger") == 0) {
        step_size = strtod(argv[2], NULL);
        return parse(argv[3], &target) ? reentrant_mode(1) : 2;
    }
    if (argc == 5 && strcmp(argv[1], "worker") == 0) {
        step_size = strtod(argv[3], NULL);
        return parse(argv[4], &target) ? worker_mode(argv[2]) : 2;
    }
    if (argc == 6 && strcmp(argv[1], "many") == 0) {
        step_size = strtod(argv[4], NULL);
        return parse(argv[5], &target) ? many_mode(atoi(argv[2]), atoi(argv[3])) : 2;
    }
    fprintf(stderr, "usage: fmi2_stress threads ROUNDS H FMU... | reentrant DEPTH H FMU | freeinlogger H FMU | "
                    "worker kill|stop H FMU | many N CYCLES H FMU\n");
    return 2;
}
