/*
 * The embedded Python of the FMUs (linux64): found, loaded and initialised by the status
 * shim before pythonfmu's binary is loaded. See python_embed.c.
 */
#ifndef LUNAR_PYTHON_EMBED_H
#define LUNAR_PYTHON_EMBED_H

#include <stddef.h>

/* Message sink: status is an fmi2Status value (0 OK ... 4 Fatal). */
typedef void (*EmbedLog)(void* env, int status, const char* message);

/*
 * Make an initialised CPython available to pythonfmu's binary in this process, once.
 *
 * resources: the FMU's resources folder (holds embedded_python.txt, written by
 * cosim/build.py). Returns 1 when Python is ready (the host's own, or one found and
 * initialised here), 0 when none fits; either way the outcome is reported through log
 * (which interpreter was chosen; or what was tried and how to fix it, as fmi2Error).
 * Thread-safe; the search runs once per process and its result is kept.
 */
int embed_python(const char* resources, EmbedLog log, void* env);

#endif
