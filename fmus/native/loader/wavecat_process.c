/*
 * wavecat native FMI 2.0 layer: the one object that every copy of the layer in a process shares.
 *
 * Each FMU carries its own copy of the loader and the bridge, and a host may load several FMUs (or
 * one FMU extracted into several folders): each copy has its own static data. Starting the Python
 * runtime must happen once per process, whatever copy asks first and from whatever thread. This
 * library (binaries/linux64/wavecat_process.so, beside the loader) defines only the symbol
 * `wavecat_process_v1`. The loader dlopens its copy with RTLD_GLOBAL and then resolves the symbol in
 * the global scope (dlsym(RTLD_DEFAULT)): the global scope is appended to, never reordered, so every
 * copy resolves the same first definition. Its locks serialize runtime start-up and the import of
 * slave modules (two threads importing the bundled `wavecat` package of two FMUs at once would see
 * each other's half-imported modules) across copies.
 * (A library exporting only this name may join the global scope without shadowing a host's symbols;
 * the loader, which exports fmi2*, must not.)
 */
#define _GNU_SOURCE
#include <pthread.h>

#include "common/wavecat_fmi2.h"

__attribute__((visibility("default"))) WcProcess wavecat_process_v1 = {WC_PROCESS_VERSION, PTHREAD_MUTEX_INITIALIZER,
                                                           PTHREAD_RECURSIVE_MUTEX_INITIALIZER_NP};
