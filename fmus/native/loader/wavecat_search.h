/* Python installations in the usual places (wavecat_search.c): what a C host without any variable set
 * finds when the FMU's bundled runtime and the build's Python are not there. Pure file-system
 * checks, no dlopen: the loader loads what this returns. */
#ifndef WAVECAT_SEARCH_H
#define WAVECAT_SEARCH_H

#include <stddef.h>

typedef struct {
    char label[160];   /* where it was found, for messages ("$VIRTUAL_ENV /x/venv") */
    char home[4096];   /* the installation prefix (Python's home) */
    char library[4200]; /* libpythonX.Y.so.1.0 */
    char path[8192];   /* the site folders that hold the modules, ':'-separated */
} WcRuntime;

/* The first installation of Python `version` ("3.11") with the shared library `library` (its file
 * name) whose site folders hold every module of `modules` (comma-separated top-level names), in
 * this order: $VIRTUAL_ENV (its pyvenv.cfg names the base installation), $CONDA_PREFIX,
 * $PYENV_ROOT/versions/<version>.* (default ~/.pyenv), /usr/local, /usr, /opt/python<version>;
 * the user site (~/.local/lib/pythonX.Y/site-packages) counts for each. 1 and `out` filled, or 0;
 * `tried` gets a "; "-separated note per place looked at and why it did not do. */
int wc_find_runtime(const char *version, const char *library, const char *modules, WcRuntime *out, char *tried,
                    size_t tried_size);

#endif
