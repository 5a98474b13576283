/* Python installations in the usual places: see wavecat_search.h. */
#define _GNU_SOURCE
#include "wavecat_search.h"

#include <dirent.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static int is_file(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static int is_dir(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

static void note(char *buf, size_t size, const char *fmt, ...) {
    size_t len = strlen(buf);
    if (len + 3 >= size) return;
    if (len) {
        memcpy(buf + len, "; ", 3);
        len += 2;
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf + len, size - len, fmt, ap);
    va_end(ap);
}

/* Does some folder of `sites` (n of them) hold the top-level module `name` (a package or a file)? */
static int has_module(char sites[][4300], int n, const char *name) {
    char p[4700];
    for (int i = 0; i < n; ++i) {
        snprintf(p, sizeof p, "%s/%s/__init__.py", sites[i], name);
        if (is_file(p)) return 1;
        snprintf(p, sizeof p, "%s/%s.py", sites[i], name);
        if (is_file(p)) return 1;
    }
    return 0;
}

enum { MAX_SITES = 6 };

/* Check the installation at `prefix` (and a venv's site folder `venv_site`, or NULL). */
static int check_prefix(const char *label, const char *prefix, const char *venv_site, const char *version,
                        const char *library, const char *modules, WcRuntime *out, char *tried, size_t tried_size) {
    char p[4400];
    snprintf(p, sizeof p, "%s/lib/python%s/os.py", prefix, version);
    if (!is_file(p)) {
        note(tried, tried_size, "%s %s (no Python %s: no lib/python%s)", label, prefix, version, version);
        return 0;
    }
    static const char *lib_dirs[] = {"lib", "lib64", "lib/x86_64-linux-gnu"};
    char lib[4400] = "";
    for (size_t i = 0; i < sizeof lib_dirs / sizeof *lib_dirs && !lib[0]; ++i) {
        snprintf(p, sizeof p, "%s/%s/%s", prefix, lib_dirs[i], library);
        if (is_file(p)) snprintf(lib, sizeof lib, "%s", p);
    }
    if (!lib[0]) {
        note(tried, tried_size, "%s %s (no %s: a Python without its shared library)", label, prefix, library);
        return 0;
    }
    char sites[MAX_SITES][4300];
    int n = 0;
    const char *home = getenv("HOME");
    char candidates[MAX_SITES][4300];
    int m = 0;
    if (venv_site) { /* a virtual environment sees its own site folder only */
        snprintf(candidates[m++], sizeof candidates[0], "%s", venv_site);
    } else {
        snprintf(candidates[m++], sizeof candidates[0], "%s/lib/python%s/site-packages", prefix, version);
        snprintf(candidates[m++], sizeof candidates[0], "%s/lib/python%s/dist-packages", prefix, version);
        snprintf(candidates[m++], sizeof candidates[0], "%s/local/lib/python%s/dist-packages", prefix, version);
        snprintf(candidates[m++], sizeof candidates[0], "%s/lib/python3/dist-packages", prefix);
        if (home && *home)
            snprintf(candidates[m++], sizeof candidates[0], "%s/.local/lib/python%s/site-packages", home, version);
    }
    for (int i = 0; i < m; ++i)
        if (is_dir(candidates[i])) snprintf(sites[n++], sizeof sites[0], "%s", candidates[i]);
    char missing[512] = "", name[128];
    for (const char *s = modules; s && *s;) {
        size_t len = strcspn(s, ",");
        snprintf(name, sizeof name, "%.*s", (int)(len < sizeof name - 1 ? len : sizeof name - 1), s);
        if (name[0] && !has_module(sites, n, name))
            snprintf(missing + strlen(missing), sizeof missing - strlen(missing), "%s%s", missing[0] ? ", " : "",
                     name);
        s += len + (s[len] == ',');
    }
    if (missing[0]) {
        note(tried, tried_size, "%s %s (Python %s without %s)", label, venv_site ? venv_site : prefix, version,
             missing);
        return 0;
    }
    snprintf(out->label, sizeof out->label, "%s", label);
    snprintf(out->home, sizeof out->home, "%s", prefix);
    snprintf(out->library, sizeof out->library, "%s", lib);
    out->path[0] = '\0';
    for (int i = 0; i < n; ++i)
        snprintf(out->path + strlen(out->path), sizeof out->path - strlen(out->path), "%s%s", i ? ":" : "", sites[i]);
    return 1;
}

/* A virtual environment: its pyvenv.cfg's `home = <prefix>/bin` names the base installation. */
static int check_venv(const char *venv, const char *version, const char *library, const char *modules, WcRuntime *out,
                      char *tried, size_t tried_size) {
    char cfg[4400], line[4400], base[4400] = "";
    snprintf(cfg, sizeof cfg, "%s/pyvenv.cfg", venv);
    FILE *f = fopen(cfg, "r");
    if (!f) {
        note(tried, tried_size, "$VIRTUAL_ENV %s (no pyvenv.cfg)", venv);
        return 0;
    }
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = '\0';
        char *eq = strchr(line, '=');
        if (!eq || strncmp(line, "home", 4) != 0 || strspn(line + 4, " \t") != (size_t)(eq - line - 4)) continue;
        const char *v = eq + 1 + strspn(eq + 1, " \t");
        snprintf(base, sizeof base, "%s", v);
    }
    fclose(f);
    size_t len = strlen(base);
    while (len && base[len - 1] == '/') base[--len] = '\0';
    if (len >= 4 && strcmp(base + len - 4, "/bin") == 0) base[len - 4] = '\0';
    if (!base[0]) {
        note(tried, tried_size, "$VIRTUAL_ENV %s (its pyvenv.cfg names no home)", venv);
        return 0;
    }
    char site[4400];
    snprintf(site, sizeof site, "%s/lib/python%s/site-packages", venv, version);
    if (!is_dir(site)) {
        note(tried, tried_size, "$VIRTUAL_ENV %s (not a Python %s environment)", venv, version);
        return 0;
    }
    return check_prefix("$VIRTUAL_ENV, based on", base, site, version, library, modules, out, tried, tried_size);
}

static int newest_first(const void *a, const void *b) { return strverscmp(*(char *const *)b, *(char *const *)a); }

/* pyenv's installations of `version` (3.11.x), the newest patch release first. */
static int check_pyenv(const char *version, const char *library, const char *modules, WcRuntime *out, char *tried,
                       size_t tried_size) {
    const char *root = getenv("PYENV_ROOT"), *home = getenv("HOME");
    char dir[4300];
    if (root && *root) snprintf(dir, sizeof dir, "%s/versions", root);
    else if (home && *home) snprintf(dir, sizeof dir, "%s/.pyenv/versions", home);
    else return 0;
    DIR *d = opendir(dir);
    if (!d) return 0;
    enum { MAX_VERSIONS = 32 };
    char *names[MAX_VERSIONS];
    int n = 0;
    size_t vlen = strlen(version);
    struct dirent *e;
    while ((e = readdir(d)) && n < MAX_VERSIONS)
        if (strncmp(e->d_name, version, vlen) == 0 && e->d_name[vlen] == '.') names[n++] = strdup(e->d_name);
    closedir(d);
    qsort(names, (size_t)n, sizeof *names, newest_first);
    int found = 0;
    for (int i = 0; i < n; ++i) {
        char prefix[4600];
        snprintf(prefix, sizeof prefix, "%s/%s", dir, names[i]);
        if (!found) found = check_prefix("pyenv", prefix, NULL, version, library, modules, out, tried, tried_size);
        free(names[i]);
    }
    if (!n) note(tried, tried_size, "pyenv %s (no %s.*)", dir, version);
    return found;
}

int wc_find_runtime(const char *version, const char *library, const char *modules, WcRuntime *out, char *tried,
                    size_t tried_size) {
    const char *venv = getenv("VIRTUAL_ENV"), *conda = getenv("CONDA_PREFIX");
    if (venv && *venv && check_venv(venv, version, library, modules, out, tried, tried_size)) return 1;
    if (conda && *conda && check_prefix("$CONDA_PREFIX", conda, NULL, version, library, modules, out, tried, tried_size))
        return 1;
    if (check_pyenv(version, library, modules, out, tried, tried_size)) return 1;
    static const char *prefixes[] = {"/usr/local", "/usr"};
    for (size_t i = 0; i < sizeof prefixes / sizeof *prefixes; ++i)
        if (check_prefix("the system's", prefixes[i], NULL, version, library, modules, out, tried, tried_size)) return 1;
    return 0;
}
